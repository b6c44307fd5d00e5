"""The presentation layer: what mjflap shows a user (terminal text), above the science it shows."""

"""Free flight: the vehicle (``model``), the rig that flies it (``rig``), its hover trim (``trim``) and the
orbit's stability (``stability``)."""

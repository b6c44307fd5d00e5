# Set-up is these two targets: each creates .venv, installs mjflap into it and runs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test replay bench harmonics clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

replay: $(STAMP)
	$(BIN)/mjflap run --out runs/nominal

bench: $(STAMP)
	$(BIN)/python benchmarks/step_loop.py
	$(BIN)/python benchmarks/thorax.py

# Regenerates the flapper's default flap shape (models/flapper/flap_harmonics.json) from the thorax.
harmonics: $(STAMP)
	$(BIN)/mjflap thorax --write-harmonics

clean:
	rm -rf $(VENV) runs build *.egg-info

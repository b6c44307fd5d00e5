# Set-up is these two targets: each creates .venv, installs mjflap into it and runs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test replay bench harmonics golden designed clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

# The whole replay into results/ (continues an interrupted one; `rm -rf results` for a fresh one).
replay: $(STAMP)
	$(BIN)/mjflap replay --out results --resume

bench: $(STAMP)
	$(BIN)/python benchmarks/step_loop.py
	$(BIN)/python benchmarks/thorax.py
	$(BIN)/python benchmarks/model_eval.py

# Regenerates the flapper's default flap shape (models/flapper/flap_harmonics.json) from the thorax.
harmonics: $(STAMP)
	$(BIN)/mjflap thorax --write-harmonics models/flapper/flap_harmonics.json

# Regenerates tests/golden/quick_replay.json from a fresh quick replay (never edit it by hand).
golden: $(STAMP)
	$(BIN)/python tests/golden_replay.py

# Regenerates models/thorax/designed.json and designed.png from the default design search (never by hand).
designed: $(STAMP)
	$(BIN)/python models/thorax/make_designed.py build/designed

clean:
	rm -rf $(VENV) runs build *.egg-info

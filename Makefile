# Set-up is these targets: each creates .venv from the lock, installs mjflap into it and runs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LOCK := requirements/test.lock
DOCS_VENV := .venv-docs
DOCS_BIN := $(DOCS_VENV)/bin
DOCS_STAMP := $(DOCS_VENV)/.installed
DOCS_LOCK := requirements/docs.lock
PYTEST := $(BIN)/python -m pytest -n auto --dist loadfile

.PHONY: test test-fast replay lock lock-docs docs examples figures pictures bench harmonics golden designed help-text clean \
	uvlm-crosscheck lattice-convergence

# The test environment: exactly the lock (every package pinned with its hashes), then mjflap itself
# as an editable install with the locked setuptools; `pip check` proves the set is consistent.
$(STAMP): pyproject.toml $(LOCK)
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e . > $(VENV)/install.log 2>&1 \
		|| { cat $(VENV)/install.log; exit 1; }
	$(BIN)/python -m pip check
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	$(PYTEST)

# The suite without the long validations (tests marked slow): a contributor's quick check.
test-fast: $(STAMP)
	$(BIN)/ruff check .
	$(PYTEST) -m "not slow"

# The whole replay into results/ (continues an interrupted one; `rm -rf results` for a fresh one).
replay: $(STAMP)
	$(BIN)/mjflap replay --out results --resume

# Regenerates requirements/test.lock: the newest versions pyproject.toml's ranges allow today, for
# CPython 3.11 on Linux, with the hashes of every file of each. Commit it with the golden files it
# was tested against (make golden).
lock:
	$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else "make lock: the lock is for CPython 3.11; give PYTHON=python3.11")'
	$(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet pip-tools==7.7.0
	build/lock-venv/bin/pip-compile --quiet --upgrade --generate-hashes --unsafe-package mjflap --no-emit-index-url \
		--no-emit-find-links --strip-extras --extra test --output-file $(LOCK) pyproject.toml requirements/build.in

# Regenerates requirements/docs.lock, the docs site's environment (the docs extra, mjflap's own
# dependencies and the build backend), the same way as the test lock.
lock-docs:
	$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else "make lock-docs: the lock is for CPython 3.11; give PYTHON=python3.11")'
	$(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet pip-tools==7.7.0
	build/lock-venv/bin/pip-compile --quiet --upgrade --generate-hashes --unsafe-package mjflap --no-emit-index-url \
		--no-emit-find-links --strip-extras --extra docs --output-file $(DOCS_LOCK) pyproject.toml requirements/build.in

# The docs environment: exactly requirements/docs.lock, then mjflap itself (the reference pages are
# generated from its parser, schemas and model registry, and its docstrings).
$(DOCS_STAMP): pyproject.toml $(DOCS_LOCK)
	rm -rf $(DOCS_VENV)
	$(PYTHON) -m venv $(DOCS_VENV)
	$(DOCS_BIN)/python -m pip install --quiet --require-hashes --no-deps -r $(DOCS_LOCK)
	$(DOCS_BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e . > $(DOCS_VENV)/install.log 2>&1 \
		|| { cat $(DOCS_VENV)/install.log; exit 1; }
	$(DOCS_BIN)/python -m pip check
	touch $(DOCS_STAMP)

# The documentation site, into site/; any warning (a broken link, a missing page) fails the build.
docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(DOCS_BIN)/mkdocs build --strict --site-dir site

# Runs every tutorial script in examples/ at its small size (MJFLAP_EXAMPLES_SMALL=1); each writes its
# figure to docs/assets/examples/, which the docs embed. MJFLAP_EXAMPLES_SMALL=0 runs the larger sizes.
EXAMPLES := $(filter-out examples/_common.py,$(sort $(wildcard examples/*.py)))
examples: $(STAMP)
	@for f in $(EXAMPLES); do echo "== $$f"; MJFLAP_EXAMPLES_SMALL=$${MJFLAP_EXAMPLES_SMALL:-1} MPLBACKEND=Agg \
		$(BIN)/python $$f || exit 1; done

# The quick replay's figures and summary for the docs' gallery and claim table (docs/assets/replay/).
figures: $(STAMP)
	$(BIN)/python scripts/replay_figures.py

# Offscreen renders of every models/*/scene.xml (docs/assets/models/NAME.png).
pictures: $(STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python scripts/render_models.py

bench: $(STAMP)
	$(BIN)/python benchmarks/step_loop.py
	$(BIN)/python benchmarks/thorax.py
	$(BIN)/python benchmarks/model_eval.py

# PteraSoftware in an environment of its own (never a dependency of mjflap), for the UVLM cross-check.
PTERA_VENV := benchmarks/.venv-ptera
PTERA_STAMP := $(PTERA_VENV)/.installed
$(PTERA_STAMP):
	rm -rf $(PTERA_VENV)
	$(PYTHON) -m venv $(PTERA_VENV)
	$(PTERA_VENV)/bin/python -m pip install --quiet "pterasoftware==5.1.0"
	touch $(PTERA_STAMP)

# mjflap's attached vortex lattice against PteraSoftware's free-wake UVLM (docs/validation-uvlm.md);
# ARGS=--diagnose adds the sensitivity studies.
uvlm-crosscheck: $(STAMP) $(PTERA_STAMP)
	$(BIN)/python benchmarks/uvlm_crosscheck.py $(ARGS)

# The vortex lattice's mesh convergence (M, N, spacing) on the cross-check family and the rig's flight
# (docs/background/vortex-lattice.md, Convergence); ARGS=--family or --rig for one part.
lattice-convergence: $(STAMP)
	$(BIN)/python benchmarks/lattice_convergence.py $(ARGS)

# Regenerates the flapper's default flap shape (models/flapper/flap_harmonics.json) from the thorax.
harmonics: $(STAMP)
	$(BIN)/mjflap thorax --write-harmonics models/flapper/flap_harmonics.json

# Regenerates mjflap/cli/help.json, each command's --help as the parser prints it (never edit it by hand;
# tests/test_cli.py holds it equal to the parser).
help-text: $(STAMP)
	$(BIN)/python -c 'import mjflap.cli as c, mjflap.cli.help_text as h; print("wrote", h.write(c.help_texts()))'

# Regenerates tests/golden/quick_replay.json and its README from a fresh quick replay (never edit them by hand).
golden: $(STAMP)
	$(BIN)/python tests/golden_replay.py

# Regenerates models/thorax/designed.json and designed.png from the default design search (never by hand).
designed: $(STAMP)
	$(BIN)/python models/thorax/make_designed.py build/designed

clean:
	rm -rf $(VENV) $(DOCS_VENV) site runs build *.egg-info

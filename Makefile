# Two entry points for a fresh machine (each creates .venv with Python 3.12 and installs the project if missing):
#   make demo   - the main job: play data -> PLATO training -> per-primitive evaluation -> report
#   make test   - the test suite (what CI runs)
PYTHON ?= python3.12
VENV := .venv
STAMP := $(VENV)/.installed-stamp
export HF_HUB_OFFLINE := 1
export HF_DATASETS_OFFLINE := 1
export WANDB_MODE := disabled

.PHONY: install test demo bench clean

$(STAMP): pyproject.toml
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --upgrade pip
	$(VENV)/bin/python -m pip install -e ".[dev]"
	@touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q

demo: $(STAMP)
	$(VENV)/bin/lerobot-plato demo

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache

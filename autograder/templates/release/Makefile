# labkit for students: `make lab` sets everything up on first use and starts JupyterLab.
# A machine needs Python {{ python }} (or newer) and make; nothing else.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
LAB_ARGS ?=
# Jupyter refuses to run as root unless told; containers often are root.
ALLOW_ROOT := $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)

.PHONY: help setup lab clean

help:
	@echo "make lab     set up .venv (first time only) and start JupyterLab on notebooks/"
	@echo "make setup   only set up .venv"
	@echo "make clean   remove .venv"

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[lab]'
	@touch $(STAMP)

setup: $(STAMP)

lab: $(STAMP)
	$(VENV)/bin/jupyter lab $(ALLOW_ROOT) $(LAB_ARGS) notebooks/

clean:
	rm -rf $(VENV) build *.egg-info

# Two entry points: `make demo` and `make test`. Both create .venv (Python 3.12) when missing.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Hands the package does not ship (Inspire, XHand) come from ../shared/hands when it is there.
export ANYDEXRT_HAND_DIR ?= $(if $(wildcard ../shared/hands),$(abspath ../shared/hands))
export OMP_WAIT_POLICY ?= PASSIVE

.PHONY: demo test lint install clean bench

$(PY):
	@PY312=$$(scripts/find-python312.sh) && echo "creating $(VENV) with $$PY312" && $$PY312 -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,bench]'
	@touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/anydexrt demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(PY) -m pytest -q tests

lint: $(STAMP)
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

clean:
	rm -rf $(VENV) build *.egg-info

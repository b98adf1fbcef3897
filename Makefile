# One-command set-up on a fresh machine: each target creates .venv and installs what it needs
# with the pinned constraints (torch first: an unpinned torch would pull a CUDA build).
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy
# bytecode and pytest's assertion rewrites cached in __pycache__ (git-ignored) even where the
# environment turns them off: without them every test worker and every subprocess a test
# starts compiles the repository's modules again (about 4 s a pytest process)
export PYTHONDONTWRITEBYTECODE =

.PHONY: install eval demo paper test test-fast lint typecheck bench mutants clean

$(STAMP): pyproject.toml constraints.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt torch==2.13.0
	$(PY) -m pip install -q -c constraints.txt -e ".[all]"
	touch $(STAMP)

install: $(STAMP)

eval: $(STAMP)  ## the benchmark: pretrained policies vs the behavior controller, standard suite
	$(VENV)/bin/cliffbot eval --out out/eval

paper: $(STAMP)  ## reproduce the paper's figures side by side
	$(VENV)/bin/cliffbot paper --out out/paper

demo: $(STAMP)  ## render a demo episode and print its metrics
	$(VENV)/bin/cliffbot play --scenario lab_triangle_60 --out out/demo.gif

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

typecheck: $(STAMP)  ## mypy on the env and the controller (settings in pyproject.toml)
	$(PY) -m mypy

test: lint typecheck  ## lint, type check, then the whole test suite (doctests included), on both cores
	$(PY) -m pytest -q -n 2 --dist worksteal

mutants: $(STAMP)  ## targeted bugs (scripts/mutants.py): each must fail its named tests; not in `make test`
	$(PY) scripts/mutants.py

test-fast: $(STAMP)  ## the suite without the tests marked slow, on both cores (under a minute)
	$(PY) -m pytest -q -m "not slow" -n 2 --dist worksteal

bench: $(STAMP)  ## steps per second against LunarLander-v3 (and multiwalker)
	$(VENV)/bin/cliffbot bench

clean:
	rm -rf $(VENV) out

# fdcoupling: `make demo` and `make test` set everything up on first use.
SHELL := /bin/bash
VENV ?= .venv
NP ?= 2
# pytest workers for the serial tests (pytest-xdist): one per core
WORKERS ?= auto

# A Python >= 3.12: $(PYTHON) if given, else python3.13, python3.12, python3, else pyenv's newest 3.12+.
FIND_PYTHON = for c in $(PYTHON) python3.14 python3.13 python3.12 python3; do \
    if command -v $$c >/dev/null 2>&1 && $$c -c 'import sys; sys.exit(sys.version_info < (3, 12))' 2>/dev/null; then \
      command -v $$c; exit 0; fi; done; \
  if command -v pyenv >/dev/null 2>&1; then \
    v=$$(pyenv versions --bare 2>/dev/null | grep -E '^3\.(1[2-9])(\.[0-9]+)?$$' | sort -V | tail -n 1); \
    if [ -n "$$v" ]; then echo "$$(pyenv root)/versions/$$v/bin/python3"; exit 0; fi; fi; \
  exit 1

.PHONY: install demo test test-fast test-serial test-mpi docs verify bench clean

$(VENV)/.installed: pyproject.toml
	@py=$$($(FIND_PYTHON)) || { echo "fdcoupling needs Python >= 3.12 (the DOLFINx wheel requires it)."; \
	  echo "Install python3.12 or newer, or run: make PYTHON=/path/to/python3.12"; exit 1; }; \
	echo "Using $$py ($$($$py --version))"; \
	[ -x $(VENV)/bin/python ] || $$py -m venv $(VENV)
	$(VENV)/bin/python -m pip install -q --upgrade pip
	$(VENV)/bin/python -m pip install -q -e ".[wheel,test,lammps]"
	@touch $@

install: $(VENV)/.installed
	@echo "fdcoupling installed: $(VENV)/bin/fdcoupling"

demo: install
	$(VENV)/bin/python demos/sedimenting_sphere.py

test: install
	$(MAKE) test-serial
	$(MAKE) test-mpi

# the inner loop: every test not marked slow, serial (a few minutes)
test-fast: install
	$(VENV)/bin/python -m pytest -n $(WORKERS) --dist worksteal -m "not slow" -p no:cacheprovider tests

test-serial: install
	$(VENV)/bin/python -m pytest -n $(WORKERS) --dist worksteal --durations=25 tests

test-mpi: install
	$(VENV)/bin/mpiexec -n $(NP) $(VENV)/bin/python -m pytest -m mpi -p no:cacheprovider --durations=10 tests

docs: install
	$(VENV)/bin/python -m pip install -q -e ".[docs]"
	$(VENV)/bin/python docs/build_demos.py
	$(VENV)/bin/python -m sphinx -b html docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

verify: install
	$(VENV)/bin/fdcoupling verify --all --level full

clean:
	rm -rf $(VENV) results docs/_build docs/demos .pytest_cache

# leafshell: `make demo` runs the headline simulation, `make test` the test suite.
# Both set up .venv first (Python >= 3.12 + the PyPI FEniCSx stack) unless LEAFSHELL_PYTHON
# names an interpreter that already has dolfinx (e.g. Debian's python3 in the Docker image).

ifeq ($(strip $(LEAFSHELL_PYTHON)),)
PY := .venv/bin/python
SETUP := setup
else
PY := $(LEAFSHELL_PYTHON)
SETUP :=
endif
MPIEXEC ?= $(shell $(PY) -c 'from leafshell.runtime.mpi_launch import mpiexec_command as m; print(m(2)[0])' 2>/dev/null || echo mpiexec)
export OMPI_ALLOW_RUN_AS_ROOT ?= 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM ?= 1
PYTEST_FLAGS ?= -q -p no:cacheprovider
OUT ?= results/leaf
# the demo runs on both cores of a 2-core machine (one rank where there is one core); the
# same states as serially (a coarse leaf checks it: tests/test_parallel.py); DEMO_RANKS=1 runs it serially
DEMO_RANKS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); [ $$n -ge 2 ] && echo 2 || echo 1)

.PHONY: setup demo demo-run demo-cantilever lint test test-serial test-mpi verify info clean

setup:
	@scripts/setup-venv .venv

demo: $(SETUP)
	$(MAKE) --no-print-directory demo-run PY=$(PY) SETUP=

demo-run:
	$(MPIEXEC) -n $(DEMO_RANKS) $(PY) -m leafshell run --out $(OUT) --overwrite

demo-cantilever: $(SETUP)
	$(PY) demos/cantilever_rollup.py --out results/cantilever

# ruff comes with the test extra (.venv); an interpreter without it (Debian's) skips the lint, saying so
lint: $(SETUP)
	@if $(PY) -m ruff --version >/dev/null 2>&1; then $(PY) -m ruff check .; \
	else echo "ruff is not installed for $(PY): lint skipped"; fi

test: $(SETUP)
	$(MAKE) --no-print-directory lint PY=$(PY) SETUP=
	$(PY) -m pytest $(PYTEST_FLAGS) tests
	$(MAKE) --no-print-directory test-mpi PY=$(PY) SETUP=

test-mpi: $(SETUP)
	$(MPIEXEC) -n 2 $(PY) -m pytest $(PYTEST_FLAGS) -m mpi tests

verify: $(SETUP)
	$(PY) -m leafshell verify

info: $(SETUP)
	$(PY) -m leafshell info

clean:
	rm -rf results .pytest_cache

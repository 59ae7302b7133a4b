# rockcd: the two set-up commands are `make demo` and `make test` (see README).
PYTHON ?= python3
PIP ?= $(PYTHON) -m pip
PYTEST ?= $(PYTHON) -m pytest

.PHONY: install test demo sanitize bench clean

install:
	$(PIP) install --quiet ".[test]"

test: install
	cd tests && $(PYTEST) -q -p no:cacheprovider

demo: install
	rockcd sweep configs/demo.yaml && rockcd report results/demo

# Every test file that drives the solver (World steps, local_nsgs through solve-fclib, sweep workers):
# `make sanitize` runs them against the AddressSanitizer + UBSan build (about 4 min on 2 cores, docs/solver.md).
SOLVER_TESTS = test_solver.py test_solver_input.py test_solver_methods.py test_solver_momentum.py test_solver_fclib_natural.py test_fclib.py test_run.py \
  test_strength.py test_api.py test_viz.py test_vtk_export.py test_bench.py test_sweep.py test_report.py \
  test_faults.py test_readers.py test_siconos.py test_stopping.py test_banded.py

# Left out of the sanitizer run: a test whose subprocess runs under a 4 GB address-space limit
# (RLIMIT_AS), where the preloaded ASan runtime cannot reserve its shadow memory and aborts before
# Python starts; it refuses a config before any solver code runs.
SANITIZE_DESELECT = -k "not test_a_config_that_is_not_a_regular_file_is_refused_unread"

# The solver built with AddressSanitizer + UBSan, the tests that drive it run against it.
sanitize: install
	$(PIP) install --quiet cmeel-eigen
	cmake -S . -B build/sanitize -DCMAKE_BUILD_TYPE=Debug -DROCKCD_SANITIZE=ON -DPython_EXECUTABLE=$$(command -v $(PYTHON)) >/dev/null
	cmake --build build/sanitize
	cd tests && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ROCKCD_SOLVER_LIB=$(CURDIR)/build/sanitize/librockcd_solver.so \
	  LD_PRELOAD="$$($(CXX) -print-file-name=libasan.so) $$($(CXX) -print-file-name=libubsan.so)" \
	  $(PYTEST) -q -p no:cacheprovider $(SANITIZE_DESELECT) $(SOLVER_TESTS)

bench: install
	$(PYTHON) benchmarks/bench_solver.py

clean:
	rm -rf build dist *.egg-info

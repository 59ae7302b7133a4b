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

# The solver built with AddressSanitizer + UBSan, the solver tests run against it.
sanitize: install
	$(PIP) install --quiet cmeel-eigen
	cmake -S . -B build/sanitize -DCMAKE_BUILD_TYPE=Debug -DROCKCD_SANITIZE=ON -DPython_EXECUTABLE=$$(command -v $(PYTHON)) >/dev/null
	cmake --build build/sanitize
	cd tests && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ROCKCD_SOLVER_LIB=$(CURDIR)/build/sanitize/librockcd_solver.so \
	  LD_PRELOAD="$$($(CXX) -print-file-name=libasan.so) $$($(CXX) -print-file-name=libubsan.so)" \
	  $(PYTEST) -q -s -p no:cacheprovider test_solver.py

bench: install
	$(PYTHON) benchmarks/bench_solver.py

clean:
	rm -rf build dist *.egg-info

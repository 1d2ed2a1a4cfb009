# The two commands a new user needs: `make demo` and `make test`. Both install
# missing Debian packages first (scripts/install-deps.sh is idempotent).
SHELL := /bin/bash
JOBS ?= $(shell nproc)
GEARSHIFT := build/bin/gearshift

.PHONY: all deps build debug asan test test-release test-asan check-format demo bench format lint clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

debug: deps
	@cmake --preset debug >/dev/null
	@cmake --build --preset debug -j $(JOBS)

asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)

test-release: build
	@ctest --preset release -j $(JOBS)

test-asan: asan
	@ctest --preset asan -j $(JOBS)

# ThreadSanitizer needs its own tree (it cannot be combined with ASan).
.PHONY: tsan test-tsan
tsan: deps
	@cmake --preset tsan >/dev/null
	@cmake --build --preset tsan -j $(JOBS)

test-tsan: tsan
	@ctest --preset tsan -j $(JOBS)

check-format:
	@bash scripts/check-format.sh

# Every test, optimized, again under AddressSanitizer + UBSan and again under
# ThreadSanitizer, plus the formatting and clang-tidy checks.
test: check-format test-release lint test-asan test-tsan

demo: build
	@mkdir -p out
	@$(GEARSHIFT) simulate --gearbox c635 --grip firm --method tdpa --log out/demo.csv
	@echo "demo: telemetry log in out/demo.csv (columns: docs/telemetry.md)"

# The Google Benchmark suite, then the control thread's wake-up latency next
# to cyclictest's at the same rate and priority (scripts/bench-latency.sh).
bench: build
	@$(GEARSHIFT)_bench --benchmark_counters_tabular=true
	@bash scripts/bench-latency.sh $(GEARSHIFT)

format:
	@git ls-files '*.cpp' '*.hpp' | xargs -r clang-format -i

lint: build
	@git ls-files 'src/*.cpp' 'app/*.cpp' | xargs -r -P $(JOBS) -n 1 clang-tidy -p build --quiet \
	  >/tmp/gearshift-tidy.log 2>&1 || { grep -v 'warnings generated' /tmp/gearshift-tidy.log; exit 1; }
	@echo "lint: clang-tidy clean"

clean:
	@rm -rf build build-debug build-asan build-tsan out

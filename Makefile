# The two commands a new user needs: `make demo` and `make test`. Both install
# missing Debian packages first (scripts/install-deps.sh is idempotent).
SHELL := /bin/bash
JOBS ?= $(shell nproc)
GEARSHIFT := build/bin/gearshift

.PHONY: all deps build build-cli debug asan test test-release test-asan check-format demo bench fuzz format lint clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

# The CLI, the Python module and the benchmarks only (what `make demo` and
# `make test` need of the optimized tree; `make build` adds the optimized tests).
build-cli: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS) --target gearshift gearshift_python gearshift_bench

debug: deps
	@cmake --preset debug >/dev/null
	@cmake --build --preset debug -j $(JOBS)

# The rig session tests serve the simulated rig on the optimized binary
# (tests/app/rig_session_test.cpp says why): test-asan builds it first.
asan: deps
	@cmake --preset asan -DGEARSHIFT_RIG_CLI=$(CURDIR)/$(GEARSHIFT) >/dev/null
	@cmake --build --preset asan -j $(JOBS)

test-release: build
	@ctest --preset release -j $(JOBS)

test-asan: build-cli asan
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

# The formatting and clang-tidy checks, the optimized build (CLI and
# benchmarks: -O2 raises warnings of its own), then every test under
# AddressSanitizer + UBSan and again under ThreadSanitizer. The optimized
# tests (the randomized ones at their full counts) are `make test-release`.
# Between them, a program of another project built against the installed
# library (make test-consumer) and the Python bindings' tests (make test-python).
test: check-format lint build-cli test-consumer test-python test-asan test-tsan

# The Python bindings (docs/python.md): pytest on tests/python with the
# optimized tree's module, compared with its CLI.
.PHONY: test-python
test-python: build-cli
	@GEARSHIFT_SOURCE_DIR=$(CURDIR) GEARSHIFT_CLI=$(CURDIR)/$(GEARSHIFT) \
	  PYTHONPATH=$(CURDIR)/build/python PYTHONDONTWRITEBYTECODE=1 \
	  /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python

# gearshift installed into a temporary prefix and used by another project:
# find_package, pkg-config and add_subdirectory (scripts/test-consumer.sh).
.PHONY: test-consumer
test-consumer: build-cli
	@bash scripts/test-consumer.sh build

# The loop the product exists for, on matching data: a profile extracted from
# recordings (of the recorder's model C635, data/recordings/), rendered on the
# simulated lever, and compared with the recording it came from.
demo: build-cli
	@mkdir -p out
	@echo "demo: 1/4 extract a profile from the static and crossgate recordings of C635"
	@$(GEARSHIFT) extract data/recordings/c635-static.csv data/recordings/c635-crossgate.csv \
	  --pattern c635 -o out/c635-extracted.toml --force --json >/dev/null
	@echo "demo: profile in out/c635-extracted.toml"
	@echo "demo: 2/4 render it: a simulated driver shifts through every gear"
	@$(GEARSHIFT) simulate --gearbox out/c635-extracted.toml --grip firm --method tdpa \
	  --log out/demo.csv --force
	@echo "demo: 3/4 replay the recording on the rendered profile: what would a driver notice?"
	@set -o pipefail; $(GEARSHIFT) validate --profile out/c635-extracted.toml \
	  --recording data/recordings/c635-static.csv | tail -n 4
	@echo "demo: 4/4 the report of the session against the recording"
	@$(GEARSHIFT) report out/demo.csv --recording data/recordings/c635-static.csv -o out/report --force
	@echo "demo: report in out/report/report.html"

# The Google Benchmark suite, then the control thread's wake-up latency next
# to cyclictest's at the same rate and priority (scripts/bench-latency.sh),
# the control timing with the dashboard open (scripts/bench-dashboard.sh),
# POST /api/disable and the control timing under a slowloris of 64
# connections (scripts/bench-slowloris.sh), and how fast a stop and a stall
# take the torque away (scripts/bench-safety.py), and the EtherCAT cyclic
# exchange at 4 kHz over a veth pair next to cyclictest (scripts/bench-ethercat.py).
bench: build-cli
	@$(GEARSHIFT)_bench --benchmark_counters_tabular=true
	@bash scripts/bench-latency.sh $(GEARSHIFT)
	@bash scripts/bench-dashboard.sh $(GEARSHIFT)
	@bash scripts/bench-slowloris.sh $(GEARSHIFT)
	@/usr/bin/python3 scripts/bench-safety.py $(GEARSHIFT)
	@/usr/bin/python3 scripts/bench-ethercat.py $(GEARSHIFT)

# Every input the CLI reads, mutated and replaced by special files, with the
# runs that crashed, hung, wrote half or reported success while rendering
# nothing counted (scripts/fuzz-inputs.py; CASES mutations per format).
CASES ?= 100
fuzz: build-cli
	@/usr/bin/python3 scripts/fuzz-inputs.py --cli $(GEARSHIFT) --cases $(CASES)

format:
	@git ls-files '*.cpp' '*.hpp' | xargs -r clang-format -i

# clang-tidy on every library and CLI source as the build compiles it: the
# unity batches (headers parsed once per batch, not once per file; the
# diagnostics still name the source files) and the sources compiled alone
# (scripts/lint-sources.sh). Needs only the configured release tree.
lint: deps
	@cmake --preset release >/dev/null
	@bash scripts/lint-sources.sh build | xargs -r -P $(JOBS) -n 1 clang-tidy -p build --quiet \
	  --checks=-bugprone-suspicious-include >/tmp/gearshift-tidy.log 2>&1 \
	  || { grep -v 'warnings generated' /tmp/gearshift-tidy.log; exit 1; }
	@echo "lint: clang-tidy clean"

clean:
	@rm -rf build build-debug build-asan build-tsan out

# The two set-up commands of the README: `make demo` and `make test`. Both install what is
# missing first (deploy/install-deps.sh, as root), then build with both cores. `make fuzz` runs
# the libFuzzer targets of fuzz/ for FUZZ_SECONDS each.
SHELL := /bin/bash
JOBS ?= 2
VOREX := build/release/cli/vorex
# Seconds per fuzz target: a `make fuzz` campaign, and the short pass of `make test`.
FUZZ_SECONDS ?= 300
FUZZ_TEST_SECONDS ?= 15

.PHONY: all deps build demo test test-release test-asan test-fuzz fuzz fuzz-build bench format format-check clean

all: build

deps:
	@bash deploy/install-deps.sh

build: deps
	cmake --preset release >/dev/null
	cmake --build --preset release -j $(JOBS)

# vorexd on loopback, a 2-robot simulated fleet on the hall world over TCP, the stored run.
demo: build
	@bash deploy/demo.sh

# Formatting first (format-check); then the Release build with -Werror, every test; then the
# unit tests again under ASan + UBSan; then each fuzz target for FUZZ_TEST_SECONDS from its seed
# corpus (fails on a crash).
test: deps format-check test-release test-asan test-fuzz

test-release:
	cmake --preset ci >/dev/null
	cmake --build --preset ci -j $(JOBS)
	ctest --preset ci

test-asan:
	cmake --preset asan >/dev/null
	cmake --build --preset asan -j $(JOBS) --target unit_tests
	ctest --preset asan

# The fuzz targets (Clang, libFuzzer + ASan + UBSan) and only what they link: core/, proto/.
fuzz-build:
	cmake --preset fuzz >/dev/null
	cmake --build --preset fuzz -j $(JOBS)

test-fuzz: fuzz-build
	FUZZ_JOBS=$(JOBS) bash fuzz/run_fuzzers.sh $(FUZZ_TEST_SECONDS)

# A campaign: each target for FUZZ_SECONDS, its corpus kept in build/fuzz/corpus/ from one run
# to the next; prints executions/s, coverage and crashes per target.
fuzz: deps fuzz-build
	FUZZ_JOBS=$(JOBS) bash fuzz/run_fuzzers.sh --campaign $(FUZZ_SECONDS)

bench: build
	build/release/bench/vorex_bench

# Every C and C++ source as .clang-format (Google, 100 columns) says, with Debian 12's
# clang-format 14. `make format-check` fails naming the files that differ; `make format` fixes.
SOURCES = $$(git ls-files '*.h' '*.cc' '*.c' 2>/dev/null || find . -path ./build -prune -o \( -name '*.h' -o -name '*.cc' -o -name '*.c' \) -print)

format:
	clang-format -i $(SOURCES)

format-check:
	@bad=$$(for f in $(SOURCES); do clang-format --dry-run -Werror "$$f" >/dev/null 2>&1 || echo "$$f"; done); \
	if [ -n "$$bad" ]; then echo "not formatted (run make format):" $$bad; exit 1; fi; \
	echo "format-check: every C/C++ source is formatted"

clean:
	rm -rf build

# The two set-up commands of the README: `make demo` and `make test`. Both install what is
# missing first (deploy/install-deps.sh, as root), then build with both cores.
SHELL := /bin/bash
JOBS ?= 2
VOREX := build/release/cli/vorex

.PHONY: all deps build demo test test-release test-asan bench format clean

all: build

deps:
	@bash deploy/install-deps.sh

build: deps
	cmake --preset release >/dev/null
	cmake --build --preset release -j $(JOBS)

# vorexd on loopback, a 2-robot simulated fleet on the hall world over TCP, the stored run.
demo: build
	@bash deploy/demo.sh

# Release build with -Werror, every test; then the unit tests again under ASan + UBSan.
test: deps test-release test-asan

test-release:
	cmake --preset ci >/dev/null
	cmake --build --preset ci -j $(JOBS)
	ctest --preset ci

test-asan:
	cmake --preset asan >/dev/null
	cmake --build --preset asan -j $(JOBS) --target unit_tests
	ctest --preset asan

bench: build
	build/release/bench/vorex_bench

format:
	clang-format -i $$(git ls-files '*.h' '*.cc')

clean:
	rm -rf build

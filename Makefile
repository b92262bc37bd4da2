# Thin wrapper over CMake presets. The two commands a new user types:
#   make demo   installs missing Debian packages, builds, renders the default scene, says where
#   make test   builds release and ASan+UBSan and runs ctest on both, the threaded suites under
#               TSan, then every fuzz target briefly (docs/testing.md)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_OUT ?= demo-out
# Seconds per fuzz target: `make fuzz` and the short run inside `make test`.
FUZZ_SECONDS ?= 60
FUZZ_CI_SECONDS ?= 40
# The short fuzz pass of `make test` is reproducible: a fixed seed and a fixed number of inputs
# per target (FUZZ_CI_RUNS), with FUZZ_CI_SECONDS as the bound on each target's time.
FUZZ_CI_RUNS ?= 6000
# The threaded suites run under ThreadSanitizer (only these are built in build-tsan/).
TSAN_SUITES = dvrx_raycast_tests dvrx_projection_tests dvrx_renderers_tests dvrx_crossval_tests \
	dvrx_serve_tests

.PHONY: all deps deps-test deps-python build asan test test-release test-asan test-tsan test-fuzz fuzz demo \
	paper format format-check clean bench bench-scaling bench-mpi bench-peers judge-peers python test-python serve test-serve load-test data

all: build

deps:
	@scripts/install-deps.sh

deps-test:
	@scripts/install-deps.sh test

deps-python:
	@scripts/install-deps.sh python

# The datasets the scenes use, into data/ (docs/inputs.md): from ../shared/data beside the clone or
# DVRX_DATA_MIRROR=folder when there, else downloaded from their original sources; SHA-256 checked;
# nothing to do when they are already there.
data:
	@python3 scripts/fetch-data.py

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)

test-release: build
	cd build && ctest --output-on-failure -j $(JOBS)

# The mpirun tests (label mpi) run in the release pass only: under ASan, Open MPI itself leaks
# (a program that only calls MPI_Init and MPI_Finalize: 121 224 bytes in 3 345 allocations with
# Debian's Open MPI 4.1.4), which LeakSanitizer reports in every rank (docs/distributed.md).
test-asan: asan
	cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS) -LE "heavy|mpi"

# TSan: the ray caster's, the projector's, both renderers', the cross-validator's and the web server's test suites (they
# render with every hardware thread; the server's runs jobs, probes and HTTP threads at once); halt_on_error makes the
# first race fail the run. tsan.supp lists what is suppressed and why.
test-tsan: deps
	@cmake --preset tsan >/dev/null
	@cmake --build --preset tsan -j $(JOBS) --target $(TSAN_SUITES)
	@export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(CURDIR)/tsan.supp"; \
	set -e; \
	for t in $(TSAN_SUITES); do build-tsan/$$t; done; \
	echo "test-tsan: no data races reported"

# libFuzzer needs clang; without it (or its runtime) the fuzz step is skipped, saying so.
fuzz: deps
	@cmake --preset fuzz >/dev/null
	@cmake --build --preset fuzz -j $(JOBS)
	@FUZZ_RUNS=$(FUZZ_RUNS) fuzz/run_fuzzers.sh build-fuzz $(FUZZ_SECONDS) $(JOBS)

test-fuzz: deps-test
	@if fuzz/have_libfuzzer.sh; then \
	    $(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(FUZZ_CI_SECONDS) FUZZ_RUNS=$(FUZZ_CI_RUNS); \
	else \
	    echo "test-fuzz: SKIPPED: clang++ with libFuzzer (-fsanitize=fuzzer) is not available"; \
	fi

test: format-check test-release test-asan test-tsan test-fuzz test-python test-serve

# The Python module (python/, docs/python.md): part of the release build once pybind11 is there.
python: deps-python build
	@echo "Use it with: PYTHONPATH=$(CURDIR)/build/python /usr/bin/python3 -c 'import dvrx'"

# pytest over the module and the examples in examples/python/ (docs/python.md).
test-python: deps-test build
	@scripts/test-python.sh build

# The web workbench (docs/serve.md) on http://127.0.0.1:8080/ with the shared data when it is there.
SERVE_ARGS ?= $(if $(wildcard ../shared/data),--data ../shared/data)
serve: build
	./build/dvrx serve $(SERVE_ARGS)

# The workbench in headless Chromium (Selenium) and the short load test (docs/serve.md).
test-serve: deps-test build
	@scripts/test-serve.sh build

# The long load test: loopback only, bounded in count and time (docs/serve.md).
load-test: build
	@scripts/load-test.sh build long

demo: build
	@mkdir -p $(DEMO_OUT)
	./build/dvrx render scenes/demo.json --algo ray-exact -o $(DEMO_OUT)/demo.exr --metric-pngs
	@echo
	@echo "== The paper's pair, expected to differ: proj-gouraud (colour interpolated across"
	@echo "   projected polygons) against ray-face-data (face data integrated along each ray)."
	@echo "   compare judges the image at idiff's tolerance 1e-6, so it says FAIL (exit 1) here."
	./build/dvrx compare scenes/demo.json -o $(DEMO_OUT)/compare.exr --report $(DEMO_OUT)/report \
	    || [ $$? -eq 1 ]
	@echo
	@echo "== A reciprocal pair, expected to agree: the same face-data model in both bases."
	./build/dvrx compare scenes/demo.json --a proj-face-data --b ray-face-data \
	    -o $(DEMO_OUT)/reciprocal.exr
	@echo
	@echo "Demo written to $(abspath $(DEMO_OUT)):"
	@ls -1 $(DEMO_OUT) | sed 's/^/  /'
	@echo "Report (open in a browser): $(abspath $(DEMO_OUT))/report/index.html"
	@echo "Inspect the layers with: build/dvrx inspect $(DEMO_OUT)/compare.exr  (or exrheader, tev)"

# The benchmark suite (docs/benchmarks.md): timings, errors against ray-exact, orders of
# convergence; writes bench/results/ and bench/RESULTS.md. About 10-15 minutes on 2 cores.
bench: build
	bench/run_suite.sh build/dvrx

# Time against volume size (64³ … 512³) and image size (256² … 2048²) with fitted exponents, and the
# resident peak against volume + 64 MiB (issue 16): bench/results/scaling/. Under a minute on a quiet
# 2-core machine (33 s on 2026-12-21), several times that when it is loaded.
bench-scaling: build
	build/bench/dvrx_scaling_bench -o bench/results/scaling

# MPI strong and weak scaling at 1-8 ranks (oversubscribed on 2 cores), the cost model fitted on
# them and its prediction at 16, 64, 256 nodes (docs/distributed.md, "Scaling"):
# bench/results/mpi-scaling/. Needs Open MPI (mpirun); about 10 minutes here. Not part of `make test`.
bench-mpi: build
	build/bench/dvrx_mpi_scaling_bench --dvrx build/dvrx -o bench/results/mpi-scaling

# dvrx beside VTK 9 and yt 4 (bench/peers/README.md); installs their Debian packages as root.
bench-peers: build
	bench/peers/run_peers.sh build/dvrx

# VTK's fixed-point and GPU ray casters judged by `dvrx judge` (docs/judge-peers.md); installs VTK.
judge-peers: build data
	bench/peers/run_judge_peers.sh build/dvrx

# The paper's Figures 6.1-6.3 as self-contained HTML reports in paper-out/fig6-N/ (docs/report.md).
paper: build data
	@scripts/make-paper.sh paper-out
	@echo
	@echo "Open $(CURDIR)/paper-out/fig6-1/index.html (and fig6-2, fig6-3) in a browser."

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

format-check: deps-test
	clang-format --dry-run --Werror $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf build build-asan build-debug build-tsan build-fuzz $(DEMO_OUT)

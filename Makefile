# Thin wrapper over CMake presets. The two commands a new user types:
#   make demo   installs missing Debian packages, builds, renders the default scene, says where
#   make test   builds release and ASan+UBSan and runs ctest on both
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_OUT ?= demo-out

.PHONY: all deps build asan test test-release test-asan demo format format-check clean

all: build

deps:
	@scripts/install-deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)

test-release: build
	cd build && ctest --output-on-failure -j $(JOBS)

test-asan: asan
	cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS)

test: test-release test-asan

demo: build
	@mkdir -p $(DEMO_OUT)
	./build/dvrx render scenes/demo.json --algo ray-exact -o $(DEMO_OUT)/demo.exr --metric-pngs
	@echo
	@echo "Demo written to $(CURDIR)/$(DEMO_OUT):"
	@ls -1 $(DEMO_OUT) | sed 's/^/  /'
	@echo "Inspect the layers with: exrheader $(DEMO_OUT)/demo.exr  (or open it in tev)"

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

format-check:
	clang-format --dry-run --Werror $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf build build-asan build-debug build-tsan $(DEMO_OUT)

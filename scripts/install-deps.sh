#!/usr/bin/env bash
# Installs the Debian packages dvrx builds on, when they are missing.
# As root: apt-get installs them. Otherwise: prints the one apt-get line and stops (exit 1).
set -euo pipefail

PACKAGES=(cmake g++ make pkg-config zlib1g-dev
          libembree-dev libtbb-dev libglm-dev libopenexr-dev libimath-dev
          catch2 libcli11-dev nlohmann-json3-dev libstb-dev
          libnifti2-dev libteem-dev openexr
          libtinygltf-dev openimageio-tools
          libcpp-httplib-dev libjs-three libgif-dev)
# `install-deps.sh test` (make test): also clang with its sanitizer and libFuzzer runtimes, for
# the fuzz pass (fuzz/have_libfuzzer.sh). clang-format is on every machine of this kind.
# `install-deps.sh python` (make python): the Python module's build and run-time packages.
PYTHON_PACKAGES=(pybind11-dev python3-dev python3-numpy)
if [[ "${1:-}" == "python" ]]; then
    PACKAGES+=("${PYTHON_PACKAGES[@]}")
fi
# `install-deps.sh test` (make test): also clang with its sanitizer and libFuzzer runtimes for the
# fuzz pass (fuzz/have_libfuzzer.sh), the Python module with pytest and matplotlib, scikit-image
# (the independent SSIM of tests/python/test_image_metrics.py), and Chromium with its driver and
# Selenium for the web workbench's browser tests, and Open MPI (the C library and mpirun) for
# the distributed renders' tests (docs/distributed.md; without it dvrx builds without MPI).
if [[ "${1:-}" == "test" ]]; then
    PACKAGES+=(clang libclang-rt-14-dev clang-format "${PYTHON_PACKAGES[@]}"
               python3-pytest python3-matplotlib python3-skimage chromium chromium-driver
               python3-selenium libopenmpi-dev openmpi-bin)
fi

missing=()
for p in "${PACKAGES[@]}"; do
    status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
    [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

line="apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends ${missing[*]}"
if [[ $(id -u) -ne 0 ]]; then
    echo "dvrx needs these Debian packages: ${missing[*]}" >&2
    echo "Run as root:" >&2
    echo "  $line" >&2
    exit 1
fi
echo "Installing missing Debian packages: ${missing[*]}"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"

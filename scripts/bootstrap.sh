#!/usr/bin/env bash
# Installs every Debian 12 package World Generator's build, tests and benchmarks need (clang-14
# and its sanitizer and libFuzzer runtimes for the fuzz targets), and a
# Python virtual environment (.venv, seeing the system's pyopenvdb, GDAL and OpenImageIO
# bindings) for the end-to-end tests. `--with-blender` adds Blender, the real client the slow
# tests import our files into; `--with-mitsuba` adds Mitsuba 3 (PyPI) and libLLVM 19 for its
# JIT variant, the reference renderer the tests compare our images with. Idempotent:
# re-running installs nothing new. Run as root.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config ccache git
  libopenvdb-dev libnanovdb-dev libboost-dev libboost-iostreams-dev libembree-dev libtbb-dev
  libopenimageio-dev libgdal-dev libtomlplusplus-dev libcli11-dev libfmt-dev libhwy-dev
  libgtest-dev libbenchmark-dev libnoise-dev libhypre-dev libtinygltf-dev libopenvdb-tools
  python3 python3-venv python3-pytest python3-numpy python3-openvdb python3-gdal python3-openimageio
  clang-14 libclang-rt-14-dev
)
with_mitsuba=0
for arg in "$@"; do
  case "$arg" in
    --with-blender) packages+=(blender) ;;
    --with-mitsuba) packages+=(libllvm19); with_mitsuba=1 ;;
    *) echo "bootstrap: unknown option $arg" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y --no-install-recommends "${missing[@]}"
fi

# Debian's python3-openvdb and python3-gdal work with /usr/bin/python3 only: build the venv on it.
# nanobind and scikit-build-core build the Python module (scripts/install-python.sh)
# distributed: worldgen.dask's engine (a LocalCluster in the tests)
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import trimesh, pytest, nanobind, scikit_build_core, distributed" 2>/dev/null; then
  [ -x .venv/bin/python ] || /usr/bin/python3 -m venv --system-site-packages .venv
  .venv/bin/python -m pip install --quiet --disable-pip-version-check "trimesh>=4,<5" "nanobind>=2.4,<3" "scikit-build-core>=0.10" \
    "distributed>=2024.8"
fi
if [ "$with_mitsuba" = 1 ] && ! .venv/bin/python -c "import mitsuba" 2>/dev/null; then
  .venv/bin/python -m pip install --quiet --disable-pip-version-check "mitsuba==3.9.1"
fi

#!/usr/bin/env bash
# Configures and builds World Generator (Release, Ninja, ccache) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
# (-U SKBUILD: `pip install .` shares build/ and adds the Python module; this script builds the rest)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -U SKBUILD "$@" >/dev/null
cmake --build build --parallel "$jobs"

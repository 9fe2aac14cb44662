#!/usr/bin/env bash
# Builds and installs the Python module `worldgen` into .venv (`pip install .`: scikit-build-core
# runs the same CMake project in build/, so after scripts/build.sh only the module is built).
# Needs scripts/bootstrap.sh done.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-build-isolation .
.venv/bin/python -c "import worldgen; print('worldgen', worldgen.__version__, 'installed in', worldgen.__file__)"

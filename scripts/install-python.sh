#!/usr/bin/env bash
# Builds and installs the Python module `worldgen` into .venv (`pip install .`: scikit-build-core
# runs the same CMake project into build/python, ccache sharing the objects of build/). Needs
# scripts/bootstrap.sh done.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-build-isolation .
.venv/bin/python -c "import worldgen; print('worldgen', worldgen.__version__, 'installed in', worldgen.__file__)"

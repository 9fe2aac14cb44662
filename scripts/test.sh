#!/usr/bin/env bash
# Every test on a fresh Debian 12 machine (as root): install what is missing, build, run the
# C++ unit tests (ctest), the end-to-end command-line tests and the comparisons with Mitsuba 3
# (pytest), the slow ones (Blender importing our files) included.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh --with-blender --with-mitsuba
bash scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 600
export WORLDGEN=build/apps/cli/worldgen
.venv/bin/python -m pytest -q -c pytest.ini tests/cli tests/mitsuba

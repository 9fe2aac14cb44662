#!/usr/bin/env bash
# Every test on a fresh Debian 12 machine (as root): install what is missing, build, run the
# C++ unit tests (ctest), the end-to-end command-line tests, the comparisons with Mitsuba 3 and
# the Python module's tests (pytest, after `pip install .`), the slow ones (Blender importing
# our files) included; then the unit tests under ASan + UBSan and under TSan, and every fuzz
# target for 30 s (replaying the kept findings first).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh --with-blender --with-mitsuba
bash scripts/build.sh
bash scripts/install-python.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 600
export WORLDGEN=build/apps/cli/worldgen
.venv/bin/python -m pytest -q -c pytest.ini tests/cli tests/mitsuba tests/python
bash scripts/sanitize.sh
bash scripts/fuzz.sh -t 30

#!/usr/bin/env bash
# The sanitized builds, each in its own folder:
#   build-sanitized.sh fuzz [TARGET…]  clang-14 with ASan + UBSan and libFuzzer's coverage,
#                                      WG_FUZZ=ON: the fuzz targets and the unit tests (build-fuzz/)
#   build-sanitized.sh thread          gcc with ThreadSanitizer: the unit tests (build-tsan/)
set -euo pipefail
cd "$(dirname "$0")/.."
kind=$1
shift
case "$kind" in
  fuzz)
    CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DWG_FUZZ=ON \
      -DWG_SANITIZE="address;undefined" >/dev/null
    cmake --build build-fuzz --parallel "$(nproc)" --target "${@:-all}"
    ;;
  thread)
    cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DWG_SANITIZE=thread -DWG_BUILD_CLI=OFF \
      -DWG_BUILD_BENCH=OFF >/dev/null
    cmake --build build-tsan --parallel "$(nproc)" --target worldgen_tests
    ;;
  *) echo "build-sanitized.sh: fuzz or thread, not $kind" >&2; exit 2 ;;
esac

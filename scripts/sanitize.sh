#!/usr/bin/env bash
# The unit tests under the sanitizers: AddressSanitizer + UndefinedBehaviorSanitizer (clang-14,
# the fuzzing build's folder build-fuzz/) and ThreadSanitizer (gcc, build-tsan/). Each must run
# clean: a report fails the run. `scripts/sanitize.sh address` or `thread` runs one of them.
set -euo pipefail
cd "$(dirname "$0")/.."
which=${1:-all}
here=$PWD
status=0
if [ "$which" = all ] || [ "$which" = address ]; then
  bash scripts/build-sanitized.sh fuzz worldgen_tests
  echo "sanitize: unit tests under ASan + UBSan"
  # (no leak check: OpenMPI, under HYPRE, leaks from plugins it unloads before LeakSanitizer
  # runs, so their frames cannot be named in a suppression)
  ASAN_OPTIONS=abort_on_error=1:detect_leaks=0:strict_string_checks=1:detect_stack_use_after_return=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$here/tests/sanitizers/ubsan.supp \
    build-fuzz/tests/worldgen_tests --gtest_brief=1 || status=1
fi
if [ "$which" = all ] || [ "$which" = thread ]; then
  bash scripts/build-sanitized.sh thread
  echo "sanitize: unit tests under TSan"
  TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$here/tests/sanitizers/tsan.supp \
    build-tsan/tests/worldgen_tests --gtest_brief=1 || status=1
fi
exit $status

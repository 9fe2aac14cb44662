#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, ASan + UBSan, WG_FUZZ=ON) into build-fuzz/ and runs
# each: first on every kept finding in fuzz/regressions/<target>/ (each must pass), then for
# SECONDS seconds (default 30: the CI smoke) from the seed corpus fuzz/make_seeds.py makes plus
# what earlier runs found (build-fuzz/corpus/). A finding stops that target; its input is
# written to build-fuzz/findings/<target>/ and the script exits 1 after the rest have run.
#   scripts/fuzz.sh                  every target, 30 s each
#   scripts/fuzz.sh -t 3600 fuzz_ply one target for an hour (a campaign: fuzz/README.md)
#   scripts/fuzz.sh -n 1000000 -t 3600  each until 10⁶ executions or an hour, whichever first
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=30
runs=-1
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    -t) seconds="$2"; shift 2 ;;
    -n) runs="$2"; shift 2 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=(fuzz_scene fuzz_ply fuzz_obj fuzz_heightmap fuzz_vdb_header fuzz_vdb fuzz_state)
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
bash scripts/build-sanitized.sh fuzz "${targets[@]}"
py=.venv/bin/python
[ -x "$py" ] || py=/usr/bin/python3
rm -rf build-fuzz/seeds && "$py" fuzz/make_seeds.py build-fuzz/seeds >/dev/null
# allocations above 6 GiB fail (std::bad_alloc) below libFuzzer's malloc limit (8 GiB; RSS stays limited to 4 GiB): a reader
# that asks for them must refuse the input, not take the machine
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=0:allocator_may_return_null=1:handle_abort=1:max_allocation_size_mb=6144
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$PWD/tests/sanitizers/ubsan.supp
status=0
for t in "${targets[@]}"; do
  bin=build-fuzz/fuzz/$t
  corpus=build-fuzz/corpus/$t findings=build-fuzz/findings/$t
  mkdir -p "$corpus" "$findings"
  mkdir -p build-fuzz/seeds/$t
  if [ "$t" = fuzz_state ]; then WG_FUZZ_WRITE_SEED=build-fuzz/seeds/$t/model.state "$bin" -runs=0 >/dev/null 2>&1 || true; fi
  [ -d build-fuzz/seeds/$t ] && cp -n build-fuzz/seeds/$t/* "$corpus/" 2>/dev/null || true
  # the kept findings, one run each
  if compgen -G "fuzz/regressions/$t/*" >/dev/null; then
    if ! "$bin" -rss_limit_mb=4096 -malloc_limit_mb=8192 fuzz/regressions/$t/* >"$findings/regressions.log" 2>&1; then
      echo "fuzz: $t fails on a kept finding:"; tail -30 "$findings/regressions.log"; status=1; continue
    fi
  fi
  log=$findings/run.log
  # fuzz_vdb forks a reader per input: no coverage from the child, so no point in more jobs
  if "$bin" "$corpus" -max_total_time="$seconds" -runs="$runs" -timeout=60 -rss_limit_mb=4096 -malloc_limit_mb=8192 -max_len=65536 \
       -artifact_prefix="$findings/" -print_final_stats=1 >"$log" 2>&1; then
    done_runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    secs=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "$seconds")
    echo "fuzz: $t: $done_runs executions in $secs s, no finding"
  else
    echo "fuzz: $t: FINDING (input in $findings/):"; grep -E "ERROR|SUMMARY|Test unit written|==.*==" "$log" | head -20
    status=1
  fi
done
exit $status

#!/usr/bin/env bash
# Runs every fuzz target for RUNS executions (default 10 000 000) or SECONDS of wall time per
# target, whichever comes first, on the seeded corpora; prints the executions each one did.
# Usage: bash fuzz/run.sh [RUNS] [SECONDS] [TARGET…]   (needs nightly and cargo-fuzz)
#
# Environment:
#   FUZZ_JOBS=N          N libFuzzer processes per target on the same corpus, RUNS/N each (the
#                        count printed is their sum); default 1
#   FUZZ_SANITIZER=none  build without AddressSanitizer (default: address). swc forbids unsafe
#                        code, and what the targets look for is panics, which libFuzzer catches
#                        either way; ASan adds only its checks of the dependencies' unsafe code,
#                        and makes `check` ~3× slower (480 against 1 400 executions/s). Debug
#                        assertions and overflow checks stay on. Built in its own target folder.
#   FUZZ_CODEGEN_UNITS=N build with N codegen units (default 1, cargo-fuzz's): 16 builds in about
#                        half the time, and the code runs somewhat slower (CI's smoke run)
#   TMPDIR=DIR           where `output_paths` makes its scratch folders; default /dev/shm when it
#                        is writable: on this machine's disk-backed /tmp the target ran ~210
#                        executions/s per job, on tmpfs ~4 400
#
# The timeout is 120 s per input: instrumented, `check` runs ~25× slower than natively (a spec
# certified in 0.7 s took over 20 s). A crash leaves its input in fuzz/artifacts/TARGET/ and
# stops that target with exit 1; copy it to tests/fuzz/TARGET/ (a regression test,
# tests/it/fuzz_regressions.rs, with a line in tests/fuzz/README.md) before fixing it.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10000000}
secs=${2:-100000}
shift $(( $# < 2 ? $# : 2 ))
targets=${*:-lower check ctrl_bin scots trajectory_csv tree_json tree_sizes output_paths}
jobs=${FUZZ_JOBS:-1}
sanitizer=${FUZZ_SANITIZER:-address}
build=(-s "$sanitizer")
[ "$sanitizer" = address ] || build+=(--target-dir "fuzz/target-$sanitizer")
[ -z "${FUZZ_CODEGEN_UNITS:-}" ] || build+=(--codegen-units "$FUZZ_CODEGEN_UNITS")
[ -d fuzz/corpus/tree_json ] || bash fuzz/seed.sh
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
status=0
for t in $targets; do
  mkdir -p "fuzz/corpus/$t"
  cargo +nightly fuzz build "${build[@]}" "$t" > /dev/null 2>&1 || {
    echo "$t: FAILED to build"; cargo +nightly fuzz build "${build[@]}" "$t" 2>&1 | tail -20
    status=1; continue; }
  logs=() pids=()
  for j in $(seq "$jobs"); do
    log=$(mktemp); logs+=("$log")
    cargo +nightly fuzz run "${build[@]}" "$t" "fuzz/corpus/$t" -- -runs=$(( runs / jobs )) \
      -max_total_time="$secs" -timeout=120 -rss_limit_mb=4096 -print_final_stats=1 \
      > "$log" 2>&1 &
    pids+=($!)
  done
  total=0 failed=0
  for j in "${!pids[@]}"; do
    if wait "${pids[$j]}"; then
      n=$(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "${logs[$j]}" | grep -o '[0-9]*$')
      total=$(( total + n ))
    else
      # Exit 72 is libFuzzer's for SIGINT (an interrupted run, not a crash): say so, with the
      # count it reached (its last status line), which the tail below may not show.
      failed=1; code=$(grep -ao 'exit status: [0-9]*' "${logs[$j]}" | tail -1)
      n=$(grep -ao '^#[0-9]*' "${logs[$j]}" | tr -d '#' | sort -n | tail -1)
      echo "$t (job $((j + 1))): FAILED (${code:-no exit status}; ${n:-0} executions reached)"
      tail -40 "${logs[$j]}"
    fi
    rm -f "${logs[$j]}"
  done
  if [ $failed = 0 ]; then
    echo "$t: $total executions in $jobs job(s), sanitizer $sanitizer, no crash"
  else
    status=1
  fi
done
exit $status

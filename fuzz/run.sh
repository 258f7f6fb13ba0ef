#!/usr/bin/env bash
# Runs every fuzz target for RUNS executions (default 10 000 000) or SECONDS of wall time per
# target, whichever comes first, on the seeded corpora; prints the executions each one did.
# Usage: bash fuzz/run.sh [RUNS] [SECONDS] [TARGET…]   (needs nightly and cargo-fuzz)
# The timeout is 120 s per input: instrumented, `check` runs ~25× slower than natively (a spec
# certified in 0.7 s took over 20 s). A crash leaves its input in fuzz/artifacts/TARGET/ and
# stops that target with exit 1; copy it to tests/fuzz/TARGET/ (a regression test,
# tests/fuzz_regressions.rs, with a line in tests/fuzz/README.md) before fixing it.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10000000}
secs=${2:-100000}
shift $(( $# < 2 ? $# : 2 ))
targets=${*:-lower check ctrl_bin scots trajectory_csv tree_json}
[ -d fuzz/corpus/tree_json ] || bash fuzz/seed.sh
status=0
for t in $targets; do
  mkdir -p "fuzz/corpus/$t"
  log=$(mktemp)
  if cargo +nightly fuzz run "$t" "fuzz/corpus/$t" -- -runs="$runs" -max_total_time="$secs" \
      -timeout=120 -rss_limit_mb=4096 -print_final_stats=1 > "$log" 2>&1; then
    echo "$t: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') executions, no crash"
  else
    echo "$t: FAILED"; tail -40 "$log"; status=1
  fi
  rm -f "$log"
done
exit $status

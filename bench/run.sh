#!/usr/bin/env bash
# Whole-process benchmark of `swc synth` on the paper's examples: median wall time of RUNS runs
# and the peak resident set size, as a user would measure them (/usr/bin/time -v).
# Usage: bash bench/run.sh [RUNS]   (default 11). Needs GNU time (Debian package `time`).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-11}
command -v /usr/bin/time >/dev/null || { echo "needs /usr/bin/time: apt-get install -y time" >&2; exit 1; }
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for spec in boost_coarse boost dwell; do
  : > "$out/times"
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o "$out/one" ./target/release/swc synth "specs/$spec.sw" -o "$out/$spec.bin" > /dev/null
    cat "$out/one" >> "$out/times"
  done
  wall=$(awk '{print $1}' "$out/times" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  rss=$(awk '{print $2}' "$out/times" | sort -n | awk '{a[NR]=$1} END {print a[NR]}')
  printf '%-14s median wall %6.3f s   peak RSS %6.1f MiB   (%d runs)\n' "$spec" "$wall" "$(awk -v r="$rss" 'BEGIN {print r / 1024}')" "$runs"
done

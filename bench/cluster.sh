#!/usr/bin/env bash
# Issue 32's measurements (bench/cluster.md): specs/heater3.sw at a finer η, synthesized by one
# process and by `mpirun -n K` for K = 1, 2, 4 (oversubscribed on a 2-core machine), each
# configuration RUNS times in turn (interleaved); per run the wall time, the peak RSS of every
# rank (GNU time inside mpirun), the rounds and the bytes exchanged; ctrl.bin compared with the
# single-process one every time. `--bind-to none`: OpenMPI binds each of up to 2 ranks to one
# core by default, and rayon then runs one thread per rank (a first run of K = 1 bound to one
# core took 68.5 s against 44.6 s for the single process).
#
#   bash bench/cluster.sh SWC ETA [RUNS [LINE]]   (SWC built with --features mpi, e.g.
#                                                  target/mpi/release/swc; ETA e.g. 0.0025;
#                                                  LINE appended to the spec, e.g. a reach box:
#                                                  "reach [20.1, 20.5] x [20.1, 20.5] x [20.1, 20.5]")
#
# Prints one line per run: what, K, wall seconds, the largest rank's peak RSS in MiB, rounds,
# exchanged bytes; then `swc check --ranks K`'s estimate for each K.
set -euo pipefail
cd "$(dirname "$0")/.."
swc=$(realpath "$1")
eta=$2
runs=${3:-3}
line=${4:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/precision eta = 0.025/precision eta = $eta/" specs/heater3.sw > "$work/heater3.sw"
grep -q "precision eta = $eta" "$work/heater3.sw"
if [ -n "$line" ]; then
  echo "$line" >> "$work/heater3.sw"
fi
timed() {
  # GNU time's line per process: peak RSS in KiB, wall seconds.
  /usr/bin/time -f "rss_kib=%M wall=%e" "$@"
}
for run in $(seq "$runs"); do
  for k in 0 1 2 4; do
    out=$work/k$k.bin
    start=$(date +%s.%N)
    if [ "$k" = 0 ]; then
      timed "$swc" synth "$work/heater3.sw" -o "$out" > "$work/summary" 2> "$work/err"
    else
      mpirun --allow-run-as-root --oversubscribe --bind-to none -n "$k" \
        /usr/bin/time -f "rss_kib=%M wall=%e" "$swc" synth "$work/heater3.sw" -o "$out" \
        > "$work/summary" 2> "$work/err"
    fi
    end=$(date +%s.%N)
    rss=$(grep -o 'rss_kib=[0-9]*' "$work/err" | cut -d= -f2 | sort -n | tail -1)
    rounds=$(sed -n 's/^  exchanged .* in \([0-9 ]*\) rounds\{0,1\} .*/\1/p' "$work/summary" | tr -d ' ')
    exchanged=$(sed -n 's/^  exchanged  *\(.*\) in .*/\1/p' "$work/summary")
    if [ "$k" = 0 ]; then
      mv "$out" "$work/ref.bin"
      what=single
    else
      what=mpirun
      cmp -s "$work/ref.bin" "$out" || { echo "cluster: K=$k ctrl.bin differs"; exit 1; }
      rm -f "$out"
    fi
    printf '%s K=%s wall=%.1f s peak_rss=%d MiB rounds=%s exchanged=%s\n' "$what" "$k" \
      "$(echo "$end - $start" | bc)" $((rss / 1024)) "${rounds:--}" "${exchanged:--}"
  done
done
for k in 1 2 4; do
  echo "check --ranks $k: $("$swc" check "$work/heater3.sw" --ranks "$k" | grep 'memory per rank')"
done

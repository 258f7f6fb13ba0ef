#!/usr/bin/env bash
# Issue 32 under a real MPI launcher: `mpirun -n K swc synth SPEC -o ctrl.bin` for K = 1 to 4
# against the single-process synthesis (the same binary started without mpirun takes the
# single-process path, the code of the default build), ctrl.bin compared byte for byte, both
# semantics; then the failures: every rank refuses what the ranks do not solve, a budget too
# small for one rank, a directory that does not take the file, a spec with errors, outputs other
# than one ctrl.bin — each a clean exit with an error and no file, none of them a hang.
#
#   bash tests/mpi/run.sh [SWC]     (SWC: an swc built with `--features mpi`; default: builds
#                                    target/mpi/release/swc, optimized: a 1.7·10⁶-point spec
#                                    on 4 oversubscribed ranks is seconds, not minutes)
#
# Needs `mpirun` (OpenMPI: apt-get install openmpi-bin libopenmpi-dev libclang-dev; .ci/run
# installs them). As root, OpenMPI wants --allow-run-as-root; on a 2-core machine 4 ranks need
# --oversubscribe.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ $# -ge 1 ]; then
  swc=$1
else
  CARGO_TARGET_DIR=$PWD/target/mpi cargo build --locked --release --features mpi --bin swc
  swc=$PWD/target/mpi/release/swc
fi
command -v mpirun > /dev/null || { echo "mpi: mpirun not found (install openmpi-bin)"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
launch() {
  # A hang is a failure: no rank may wait for a dead one.
  timeout 300 mpirun --allow-run-as-root --oversubscribe -n "$@"
}
failures=0
fail() {
  echo "mpi: FAIL $*"
  failures=$((failures + 1))
}

# Safety: 2-D and 3-D, a disturbance (boost_drift), an avoid box and a three-dimensional
# lattice of ragged rows; heater3's halo is its whole lattice, boost_coarse's a few rows.
# Reach-avoid: unions of avoid boxes (`choice` in the spec), a target partly unsafe, heater3
# with a target (1.1·10⁶ points, 21 levels: the steps are streamed too); reach-and-stay: the
# example specs/boost_regulate.sw (6.4·10⁵ points, ctrl.bin version 2) and a small one.
# Recurrence: heater3 with a target to visit again and again, and tests/cases' example without
# its dwell time.
cp specs/heater3.sw "$work/heater3_reach.sw"
echo "reach [20.1, 20.5] x [20.1, 20.5] x [20.1, 20.5]" >> "$work/heater3_reach.sw"
cp specs/heater3.sw "$work/heater3_recur.sw"
echo "recur [20.1, 20.9] x [20.1, 20.9] x [20.1, 20.9]" >> "$work/heater3_recur.sw"
grep -v '^dwell' tests/cases/ok/recurrence.sw > "$work/recurrence.sw"
specs=(specs/boost_coarse.sw specs/boost_drift.sw specs/heater3.sw
  tests/cases/ok/three_dimensional.sw tests/cases/ok/between_samples.sw
  tests/cases/ok/reach_avoid.sw tests/cases/ok/target_partly_unsafe.sw "$work/heater3_reach.sw"
  specs/boost_regulate.sw tests/cases/ok/reach_stay.sw "$work/heater3_recur.sw" "$work/recurrence.sw")
compared=0
for spec in "${specs[@]}"; do
  for sem in adversarial choice; do
    ref=$work/ref.bin
    "$swc" synth "$spec" --semantics "$sem" -o "$ref" > /dev/null
    for k in 1 2 3 4; do
      got=$work/k$k.bin
      if ! launch "$k" "$swc" synth "$spec" --semantics "$sem" -o "$got" > "$work/out" 2> "$work/err"; then
        fail "$spec $sem on $k ranks: exit status"
        cat "$work/err"
        continue
      fi
      if cmp -s "$ref" "$got"; then
        compared=$((compared + 1))
      else
        fail "$spec $sem on $k ranks: ctrl.bin differs from the single-process one"
      fi
      # Rank 0 alone prints the summary, with the ranks' line (the spec's name once).
      if [ "$(grep -c '^swc synth:' "$work/out")" != 1 ] || ! grep -q "^  ranks  *$k " "$work/out"; then
        fail "$spec $sem on $k ranks: the summary is not rank 0's alone"
        cat "$work/out"
      fi
      rm -f "$got"
    done
  done
done
echo "mpi: $compared controllers (safety, reach-avoid, reach-and-stay, recurrence) on 1 to 4 ranks byte-identical to the single-process ones"

# The failures: exit status, one error (from rank 0) and no file.
refuse() {
  local want=$1 what=$2
  shift 2
  local out=$work/refused.bin
  rm -f "$out"
  local status=0
  launch 3 "$swc" synth "$@" > "$work/out" 2> "$work/err" || status=$?
  if [ "$status" = 0 ]; then
    fail "$what: exit status 0"
  elif [ "$status" = 124 ]; then
    fail "$what: hung (timeout)"
  fi
  if ! grep -q -- "$want" "$work/err"; then
    fail "$what: no \`$want\` in the errors"
    cat "$work/err"
  fi
  # The spec's errors are reported once, by rank 0, not by every rank.
  if [ "$(grep -c -- "$want" "$work/err")" != 1 ]; then
    fail "$what: \`$want\` printed $(grep -c -- "$want" "$work/err") times"
  fi
  if [ -e "$out" ]; then
    fail "$what: a file was written"
  fi
}
refuse distributed_inapplicable "a dwell spec" specs/dwell.sw -o "$work/refused.bin"
refuse distributed_inapplicable "nonlinear modes" specs/pendulum.sw -o "$work/refused.bin"
refuse memory_budget "a budget of 1 MiB per rank" specs/heater3.sw --max-memory 1M -o "$work/refused.bin"
refuse "its directory" "a missing directory" specs/heater3.sw -o "$work/none/refused.bin"
refuse "one ctrl.bin" "a JSON output" specs/heater3.sw -o "$work/refused.bin" -o "$work/refused.json"
printf 'system broken\nstate x\nmode a { der x = -x }\n' > "$work/broken.sw"
refuse "the spec has no sampling period" "a spec with errors" "$work/broken.sw" -o "$work/refused.bin"

# A rank killed from outside during the work (the OOM killer, a lost node): the launcher ends
# the others, no ctrl.bin is left, nothing hangs. heater3 at η = 0.005 (2.2·10⁸ points) runs
# for seconds on 3 ranks; rank 1 is killed once it has run for one.
sed 's/precision eta = 0.025/precision eta = 0.005/' specs/heater3.sw > "$work/fine.sw"
rm -f "$work/killed.bin"
launch 3 "$swc" synth "$work/fine.sw" -o "$work/killed.bin" > "$work/out" 2> "$work/err" &
launched=$!
victim=
for _ in $(seq 100); do
  for pid in $(pgrep -f "synth $work/fine.sw" || true); do
    if tr '\0' '\n' < "/proc/$pid/environ" 2> /dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then
      victim=$pid
    fi
  done
  [ -n "$victim" ] && break
  sleep 0.1
done
status=0
if [ -z "$victim" ]; then
  fail "a killed rank: rank 1 never started"
  wait "$launched" || true
else
  sleep 1
  kill -9 "$victim" 2> /dev/null || true
  wait "$launched" || status=$?
  if [ "$status" = 0 ]; then
    fail "a killed rank: exit status 0"
  elif [ "$status" = 124 ]; then
    fail "a killed rank: hung (timeout)"
  fi
  if ls -a "$work" | grep -q 'killed'; then
    fail "a killed rank: a file was left"
  fi
fi

if [ "$failures" != 0 ]; then
  echo "mpi: $failures failures"
  exit 1
fi
echo "mpi: ok (refusals: 6, each once from rank 0, no file, no hang; a killed rank ends the job, no file)"

#!/usr/bin/env bash
# Seed corpora for the fuzz targets (fuzz/corpus/TARGET), from the repository's own inputs:
# every spec and test case (check), controller files, SCOTS files and trajectories that swc
# writes for small specs (ctrl_bin, scots, trajectory_csv). Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --quiet
swc=target/debug/swc
c=fuzz/corpus
mkdir -p $c/check $c/lower $c/ctrl_bin $c/scots $c/trajectory_csv $c/tree_json $c/tree_sizes $c/output_paths
for f in specs/*.sw $(find tests/cases -name '*.sw'); do
  cp "$f" "$c/check/$(echo "$f" | tr '/' '_')"
  cp "$f" "$c/lower/$(echo "$f" | tr '/' '_')"
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for spec in specs/boost_coarse.sw tests/cases/ok/reach_avoid.sw tests/cases/ok/reach_stay.sw \
            tests/cases/ok/recurrence.sw; do
  b=$(basename "$spec" .sw)
  $swc synth "$spec" -o "$tmp/$b.bin" -o "$tmp/$b.scs" > /dev/null
  cp "$tmp/$b.bin" "$c/ctrl_bin/$b.bin"
  cp "$tmp"/"$b"*.scs "$c/scots/" 2>/dev/null || true
done
for spec in specs/boost_coarse.sw tests/cases/ok/common_with_dwell.sw; do
  b=$(basename "$spec" .sw)
  $swc synth "$spec" -o "$c/tree_json/$b.tree.json" > /dev/null
done
$swc synth specs/boost_coarse.sw -o "$c/tree_json/boost_coarse_sets.tree.json" --tree-leaves sets > /dev/null
# Trees with a target (a steps tree) and keep trees (issue 35).
for spec in tests/cases/ok/reach_avoid.sw tests/cases/ok/reach_stay.sw tests/cases/ok/recurrence.sw; do
  b=$(basename "$spec" .sw)
  $swc synth "$spec" -o "$c/tree_json/$b.tree.json" > /dev/null
  $swc synth "$spec" -o "$c/tree_json/${b}_keep.tree.json" --tree-leaves keep > /dev/null
done
# The inputs earlier runs reported (tests/fuzz/TARGET/), kept as regression tests.
for d in tests/fuzz/*/; do
  t=$(basename "$d")
  for f in "$d"*; do cp "$f" "$c/$t/regression_$(basename "$f")"; done
done
$swc simulate specs/boost_coarse.sw "$tmp/boost_coarse.bin" --from 1.5,5.75 --steps 20 \
  --dense 4 -o "$c/trajectory_csv/boost_coarse.csv" > /dev/null
echo "seeded: $(ls $c/check | wc -l) specs, $(ls $c/ctrl_bin | wc -l) controllers, $(ls $c/scots | wc -l) SCOTS files, $(ls $c/trajectory_csv | wc -l) trajectories, $(ls $c/tree_json | wc -l) tree files"

#!/usr/bin/env bash
# The Python package's tests (issue 33), as a user installs it: a fresh venv in a temp dir,
# `pip install ./python numpy pytest scipy matplotlib`, then pytest, which compares every query
# with the CLI (scipy and matplotlib for the solve_ivp plant, the plots and docs/python.md's
# worked example).
#
#   bash python/ci.sh            # from anywhere; .ci/run runs it after clippy
#
# SWC_BIN is the CLI to compare with (default: target/debug/swc, which `cargo test` builds).
# The extension is built into CARGO_TARGET_DIR (default: python/target, never the main
# target/, so that it does not collide with or invalidate the main builds), with the profile
# `ci` of python/Cargo.toml (opt-level 1: a fresh build takes about 70 % of release's CPU time,
# bench/python.md; SWC_PYTHON_PROFILE=release for the user's build).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export SWC_BIN=${SWC_BIN:-$root/target/debug/swc}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/python/target}
export MATURIN_PEP517_ARGS="--profile ${SWC_PYTHON_PROFILE:-ci}"
# No __pycache__ or .pytest_cache left in the tree.
export PYTHONDONTWRITEBYTECODE=1
if [ ! -x "$SWC_BIN" ]; then
  echo "python/ci.sh: the CLI $SWC_BIN is missing: run \`cargo build\` first (or set SWC_BIN)" >&2
  exit 1
fi
venv=$(mktemp -d)
trap 'rm -rf "$venv"' EXIT
start=$(date +%s)
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "$root/python" numpy pytest scipy matplotlib
echo "python/ci.sh: installed in $(( $(date +%s) - start )) s"
# From the temp dir: `python -m` puts the working directory first on sys.path, and python/swc
# (the sources, without the built extension) must not shadow the installed package.
cd "$venv"
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/python/tests"
echo "python/ci.sh: done in $(( $(date +%s) - start )) s"

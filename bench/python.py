#!/usr/bin/env python3
"""Issue 33, point 5: the Python package's `Controller.choose` on 10⁶ random states of the boost
converter against the C output's controller on the same states (bench/python.md).

    python bench/python.py [--swc target/release/swc] [--runs 7] [--n 1000000]

Run it with a Python that has the package installed (`pip install ./python`). It synthesizes
specs/boost.sw into ctrl.bin and ctrl.c (the CLI given), compiles bench/python.c against ctrl.c
with `cc -O2`, draws the states (uniform on the lattice's box, seed 0), and then, interleaved
run by run, times in fresh processes:

- C: the N queries (swc_init_mode + swc_step per state, the harness's own clock);
- Python: `swc.load(ctrl.bin)` + `ctl.choose(states, 0)` (perf_counter around both; the states
  already in memory, as the C harness has them), with the default threads and with
  RAYON_NUM_THREADS=1;

and the whole process of each (start to exit, wall clock). Every run's decisions are compared
with C's, state by state. Prints the medians and the ratios.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import sys, time
t_start = time.perf_counter()
import numpy as np
import swc
t_import = time.perf_counter()
x = np.fromfile(sys.argv[1], dtype=np.float64).reshape(-1, 2)
t0 = time.perf_counter()
ctl = swc.load(sys.argv[2])
t1 = time.perf_counter()
d = ctl.choose(x, 0)
t2 = time.perf_counter()
d.astype(np.int64).tofile(sys.argv[3])
print(t2 - t0, t1 - t0, t2 - t1, t_import - t_start)
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--swc", default=os.environ.get("SWC_BIN", str(REPO / "target" / "release" / "swc")))
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--cc", default=os.environ.get("CC", "cc"))
    args = ap.parse_args()

    import swc  # noqa: F401  (fail early if the package is not installed)

    work = Path(tempfile.mkdtemp(prefix="swc-bench-python-"))
    subprocess.run(
        [args.swc, "synth", REPO / "specs" / "boost.sw", "-o", work / "ctrl.bin", "-o", work / "ctrl.c"],
        check=True, stdout=subprocess.DEVNULL,
    )
    harness = work / "harness"
    subprocess.run(
        [args.cc, "-O2", "-I", work, REPO / "bench" / "python.c", work / "ctrl.c", "-lm", "-o", harness],
        check=True,
    )
    lattice_box = ([1.3, 5.7], [1.7, 5.8])
    states = np.random.default_rng(0).uniform(*lattice_box, size=(args.n, 2))
    states.tofile(work / "states.f64")
    child = work / "child.py"
    child.write_text(CHILD)

    c_out, py_out = work / "c.i64", work / "py.i64"
    rows = {"C": [], "C process": [], "Python": [], "Python process": [], "Python 1 thread": [],
            "Python 1 thread process": [], "load": [], "choose": [], "import": []}
    expect = None
    for r in range(args.runs):
        t = time.perf_counter()
        out = subprocess.run([harness, work / "states.f64", str(args.n), c_out], check=True,
                             capture_output=True, text=True).stdout
        rows["C process"].append(time.perf_counter() - t)
        rows["C"].append(float(out))
        c = np.fromfile(c_out, dtype=np.int64)
        if expect is None:
            expect = c
        assert (c == expect).all()
        for threads, key in [(None, "Python"), ("1", "Python 1 thread")]:
            env = dict(os.environ)
            if threads:
                env["RAYON_NUM_THREADS"] = threads
            else:
                env.pop("RAYON_NUM_THREADS", None)
            t = time.perf_counter()
            out = subprocess.run([sys.executable, child, work / "states.f64", work / "ctrl.bin", py_out],
                                 check=True, capture_output=True, text=True, env=env).stdout
            rows[f"{key} process"].append(time.perf_counter() - t)
            total, load, choose, imp = map(float, out.split())
            rows[key].append(total)
            if threads is None:
                rows["load"].append(load)
                rows["choose"].append(choose)
                rows["import"].append(imp)
            py = np.fromfile(py_out, dtype=np.int64)
            assert (py == expect).all(), "the Python decisions differ from the C output's"
    med = {k: statistics.median(v) for k, v in rows.items()}
    winning = (expect >= 0).mean()
    print(f"{args.n} states of boost (uniform on [1.3, 1.7] × [5.7, 5.8], {winning:.1%} winning), "
          f"medians of {args.runs} interleaved runs; decisions identical in every run")
    print(f"  C output, the queries             {med['C'] * 1e3:8.1f} ms")
    print(f"  Python load + choose              {med['Python'] * 1e3:8.1f} ms   "
          f"({med['Python'] / med['C']:.2f}× C; load {med['load'] * 1e3:.1f} ms, choose {med['choose'] * 1e3:.1f} ms)")
    print(f"  Python load + choose, 1 thread    {med['Python 1 thread'] * 1e3:8.1f} ms   "
          f"({med['Python 1 thread'] / med['C']:.2f}× C)")
    print(f"  whole processes: C {med['C process'] * 1e3:.0f} ms, Python {med['Python process'] * 1e3:.0f} ms "
          f"(1 thread {med['Python 1 thread process'] * 1e3:.0f} ms; importing numpy and swc {med['import'] * 1e3:.0f} ms)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The abstraction on cells against SCOTS v0.2 (issue 31, item 4): whole `swc synth` of
specs/vehicle.sw (SCOTS's maze), specs/pendulum_cells.sw (SCOTS's pendulum at τs = 0.5) and
specs/boost_cells.sw (the paper's boost without its certificate), and the vehicle under
`guarantee plant` (its walls kept between samples too), as RUNS processes, interleaved:
median wall time, the largest peak RSS, the median stage times, cells, transitions and the
winning set. SCOTS's figures are quoted (issue 31; SCOTS is not built here).
Usage: python3 bench/cells.py [RUNS]  (default 7)."""
import json, os, resource, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 7
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")
cases = ["vehicle", "vehicle_plant", "pendulum_cells", "boost_cells"]
scots = {
    "vehicle": "SCOTS v0.2: 35.8 M transitions, 48 018 winning, 3.4 s, 266 MB",
    "pendulum_cells": "SCOTS v0.2: 956 825 winning, 1.7–2.1 s, 135 MB",
    "boost_cells": "specs/boost.sw (certified, same spacing): 259 763 winning",
    "vehicle_plant": "the same maze at sampling instants only: see `vehicle`",
}
walls = {c: [] for c in cases}
rss = {c: 0 for c in cases}
stages = {c: {} for c in cases}
last = {}
with tempfile.TemporaryDirectory() as out:
    # The vehicle with `guarantee plant`, written beside the outputs.
    with open(f"{root}/specs/vehicle.sw") as f:
        plant = f.read() + "\nguarantee plant\n"
    with open(f"{out}/vehicle_plant.sw", "w") as f:
        f.write(plant)
    spec = {c: f"{root}/specs/{c}.sw" for c in cases}
    spec["vehicle_plant"] = f"{out}/vehicle_plant.sw"
    for _ in range(runs):
        for c in cases:
            t = time.perf_counter()
            r = subprocess.run(
                ["/usr/bin/time", "-f", "%M", swc, "synth", spec[c],
                 "-o", f"{out}/{c}.bin", "--json"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=True, text=True)
            walls[c].append(time.perf_counter() - t)
            rss[c] = max(rss[c], int(r.stderr.strip().splitlines()[-1]))
            last[c] = json.loads(r.stdout)
            for k, s in last[c]["stage_seconds"].items():
                stages[c].setdefault(k, []).append(s)
for c in cases:
    j = last[c]
    print(f"{c}: {j['cells']:,} cells, {j['transitions']:,} transitions, "
          f"{j['winning']:,} winning; median wall {statistics.median(walls[c]):.2f} s, "
          f"peak RSS {rss[c] / 1024:.0f} MiB ({runs} runs)")
    print("  stages (median): " + ", ".join(
        f"{k} {statistics.median(v):.3f} s" for k, v in stages[c].items()))
    print(f"  {scots[c]}")

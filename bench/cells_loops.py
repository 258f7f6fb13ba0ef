#!/usr/bin/env python3
"""Closed loops of a controller on cells under its disturbance (issue 30 item 5, issue 31):
RUNS starts drawn uniformly from the domain, those in a winning cell kept, each simulated by
`swc simulate --disturbance random` (w uniform from the box on 16 pieces a period) for at most
PERIODS periods (a reach-avoid run stops at the target); prints how many runs held every
guarantee, how many broke one (exit 3), and the arrival times.
Usage: python3 bench/cells_loops.py SPEC CTRL [RUNS] [PERIODS] [random|worst]  (defaults 1000,
1000, random; SWC=path selects the binary, default target/release/swc)."""
import os, random, re, statistics, subprocess, sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
spec, ctrl = sys.argv[1], sys.argv[2]
runs = int(sys.argv[3]) if len(sys.argv) > 3 else 1000
periods = int(sys.argv[4]) if len(sys.argv) > 4 else 1000
kind = sys.argv[5] if len(sys.argv) > 5 else "random"
swc = os.environ.get("SWC", os.path.join(root, "target", "release", "swc"))
text = open(spec).read()
# The domain's box: `domain [a, b] x [c, d] …` with constant expressions swc prints back.
check = subprocess.run([swc, "check", spec, "--json"], stdout=subprocess.PIPE, text=True, check=True)
import json
cells = json.loads(check.stdout)["cells"]
lo = cells["origin"]
hi = [o + k * w for o, k, w in zip(cells["origin"], cells["per_axis"], cells["widths"])]
rng = random.Random(1)
held = broke = tried = 0
arrivals = []
while held + broke < runs:
    tried += 1
    x = [rng.uniform(a, b) for a, b in zip(lo, hi)]
    r = subprocess.run([swc, "simulate", spec, ctrl, "--from", ",".join(repr(v) for v in x),
                        "--steps", str(periods), "--disturbance", kind,
                        "--seed", str(tried)],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode == 1 and "not in a winning cell" in r.stderr:
        continue
    if r.returncode == 0:
        held += 1
        m = re.search(r"at the target after (\d+)", r.stdout)
        if m:
            arrivals.append(int(m.group(1)))
    elif r.returncode == 3:
        broke += 1
        print("VIOLATION from", x, r.stdout.strip().splitlines()[-1])
    else:
        sys.exit(f"swc simulate failed ({r.returncode}): {r.stderr}")
print(f"{held + broke} runs from winning starts ({tried} drawn), {kind} disturbance: "
      f"{held} held every guarantee, "
      f"{broke} broke one")
if arrivals:
    print(f"  at the target after {min(arrivals)}–{max(arrivals)} periods "
          f"(median {statistics.median(arrivals)})")

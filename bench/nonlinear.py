#!/usr/bin/env python3
"""Benchmark of nonlinear modes (issue 10), on this machine's 2 cores:
- `swc check` of each nonlinear example (region proof and flow-error bound included): median
  wall time of RUNS processes;
- the abstraction of a 2-D nonlinear spec with about 10⁶ lattice points and 3 modes (the
  pendulum of specs/pendulum.sw on a finer lattice, ε = 0.1 instead of 0.15):
  median over RUNS of `swc synth --json`'s stage times (check, abstract, solve, write).
Usage: python3 bench/nonlinear.py [RUNS]  (default 5)."""
import json, os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")
for spec in ["pendulum", "tanks"]:
    cmd = [swc, "check", os.path.join(root, "specs", f"{spec}.sw")]
    walls = []
    for _ in range(max(runs, 11)):
        t = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
        walls.append(time.perf_counter() - t)
    print(f"check {spec:<9} median wall {statistics.median(walls)*1000:7.1f} ms"
          f"   ({len(walls)} runs)")
with tempfile.TemporaryDirectory() as out:
    text = open(os.path.join(root, "specs", "pendulum.sw")).read()
    text = text.replace("precision epsilon = 0.15", "precision epsilon = 0.1")
    path = os.path.join(out, "pendulum_fine.sw")
    open(path, "w").write(text)
    stages, points = {}, None
    for _ in range(runs):
        r = subprocess.run([swc, "synth", path, "-o", f"{out}/p.bin", "--json"],
                           stdout=subprocess.PIPE, check=True, text=True)
        v = json.loads(r.stdout)
        points = v["lattice_points"]
        for name, t in v["stage_seconds"].items():
            stages.setdefault(name, []).append(t)
    line = ", ".join(f"{k} {statistics.median(t)*1000:.0f} ms" for k, t in stages.items())
    print(f"synth pendulum_fine ({points} lattice points, 3 modes): median {line}"
          f"   ({runs} runs)")

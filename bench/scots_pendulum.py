#!/usr/bin/env python3
"""SCOTS's pendulum against swc (issue 29, item 4): specs/pendulum_scots.sw (θ' = ω,
ω' = −sin θ − ω + u, u ∈ {−0.4, 0, 0.4}, spacing 0.002 on [−1, 1]², 1 002 001 lattice points,
τs = 0.3, safety on the domain). Whole `swc synth` (the region's tubes and κ proof, the proven
flow error, the abstraction, the game, ctrl.bin) as RUNS processes: median wall and CPU time,
the largest peak RSS, and the medians of the stage times `--json` reports.

SCOTS v0.2 on the same pendulum, grid and sampling period (RK4 with 5 sub-steps and a Lipschitz
growth bound, no error bound): 1.49 s wall and 130 MB on an idle 2-core machine, 1.27 s of it
the abstraction (measured outside the project; issue 29). SCOTS is not built here.
Usage: python3 bench/scots_pendulum.py [RUNS]  (default 7)."""
import json, os, resource, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 7
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")
spec = os.path.join(root, "specs", "pendulum_scots.sw")
walls, cpus, stages, rss = [], [], {}, 0
with tempfile.TemporaryDirectory() as out:
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        r = subprocess.run([swc, "synth", spec, "-o", f"{out}/p.bin", "--json"],
                           stdout=subprocess.PIPE, check=True, text=True)
        walls.append(time.perf_counter() - t)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        rss = max(rss, after.ru_maxrss)  # KiB, the largest child so far
        for name, s in json.loads(r.stdout)["stage_seconds"].items():
            stages.setdefault(name, []).append(s)
print(f"swc synth pendulum_scots: median wall {statistics.median(walls):.3f} s, "
      f"CPU {statistics.median(cpus):.3f} s, peak RSS {rss / 1024:.0f} MiB ({runs} runs)")
print("  stages (median): " +
      ", ".join(f"{k} {statistics.median(v) * 1000:.0f} ms" for k, v in stages.items()))
print("  SCOTS v0.2 (issue 29): 1.49 s wall, 130 MB, abstraction 1.27 s")

#!/usr/bin/env python3
"""Issue 12's speed criterion: `swc synth` of a reach-and-stay spec against the safety synthesis
of the same system, whole process, runs interleaved (A B A B …) so that the shared machine's
drift hits both alike. Prints the median wall of each and their ratio; also recurrence.
Usage: python3 bench/objectives.py [RUNS]  (default 21)."""
import os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 21
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")
pairs = [("boost", "boost_regulate"), ("dwell", "patrol")]
with tempfile.TemporaryDirectory() as out:
    for base, objective in pairs:
        cmds = {s: [swc, "synth", os.path.join(root, "specs", f"{s}.sw"), "-o", f"{out}/{s}.bin"]
                for s in (base, objective)}
        walls = {s: [] for s in cmds}
        for _ in range(runs):
            for s, cmd in cmds.items():
                t = time.perf_counter()
                subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
                walls[s].append(time.perf_counter() - t)
        med = {s: statistics.median(w) for s, w in walls.items()}
        print(f"{base:<8} {med[base]*1000:7.1f} ms   {objective:<15} {med[objective]*1000:7.1f} ms"
              f"   ratio {med[objective]/med[base]:.2f}   (medians of {runs} interleaved runs)")

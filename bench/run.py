#!/usr/bin/env python3
"""Whole-process benchmark of `swc synth` on the paper's examples, as a user would measure it:
the median wall time of RUNS runs (perf_counter around the process; the machine's 2 cores) and
the peak resident set size (GNU time's %M over 3 more runs; Debian package `time`).
Usage: python3 bench/run.py [RUNS]  (default 21)."""
import os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 21
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")
with tempfile.TemporaryDirectory() as out:
    for spec in ["boost_coarse", "boost", "dwell"]:
        cmd = [swc, "synth", os.path.join(root, "specs", f"{spec}.sw"), "-o", f"{out}/{spec}.bin"]
        walls = []
        for _ in range(runs):
            t = time.perf_counter()
            subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
            walls.append(time.perf_counter() - t)
        rss = 0
        for _ in range(3):
            r = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True, check=True)
            rss = max(rss, int(r.stderr.strip().splitlines()[-1]))
        print(f"{spec:<13} median wall {statistics.median(walls)*1000:7.1f} ms   "
              f"min {min(walls)*1000:7.1f} ms   peak RSS {rss/1024:6.1f} MiB   ({runs} runs)")

#!/usr/bin/env python3
"""Interleaved A/B timing of `swc synth` builds or flags on one spec: each configuration runs in
turn (A B C A B C …) RUNS times, so that the shared machine's drift hits all alike. Prints, per
configuration, the median wall (with min and max), the peak RSS over the runs (GNU time's %M;
Debian package `time`) and the first 12 hex digits of the SHA-256 of the ctrl.bin it wrote.

Usage: python3 bench/ab.py RUNS SPEC LABEL=SWC[,EXTRA_ARG…] …
e.g.   python3 bench/ab.py 61 specs/dwell.sw old=/tmp/swc-f3eb563 new=target/release/swc \\
           stored=target/release/swc,--abstraction,stored

Differences of a few per cent need 41 runs or more here; for smaller ones count instructions
with `valgrind --tool=callgrind` instead."""
import hashlib, os, statistics, subprocess, sys, tempfile, time

if len(sys.argv) < 4:
    sys.exit(__doc__)
runs, spec = int(sys.argv[1]), sys.argv[2]
configs = []
for arg in sys.argv[3:]:
    label, rest = arg.split("=", 1)
    swc, *extra = rest.split(",")
    configs.append((label, swc, extra))
walls = {label: [] for label, _, _ in configs}
peak = {label: 0 for label, _, _ in configs}
digest = {}
with tempfile.TemporaryDirectory() as out:
    for _ in range(runs):
        for label, swc, extra in configs:
            path = os.path.join(out, f"{label}.bin")
            t = time.perf_counter()
            r = subprocess.run(["/usr/bin/time", "-f", "%M", swc, "synth", spec, "-o", path, *extra],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=True)
            walls[label].append(time.perf_counter() - t)
            peak[label] = max(peak[label], int(r.stderr.strip().splitlines()[-1]))
            digest[label] = hashlib.sha256(open(path, "rb").read()).hexdigest()[:12]
for label, _, _ in configs:
    w = walls[label]
    print(f"{label:>16}: median {statistics.median(w):8.3f} s  (min {min(w):.3f}, max {max(w):.3f})"
          f"  peak {peak[label] / 1024:7.1f} MiB  ctrl {digest[label]}  ({runs} runs)", flush=True)

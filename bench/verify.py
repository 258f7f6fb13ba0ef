#!/usr/bin/env python3
"""Issue 35, item 2: `swc verify` against `swc synth` on every spec in specs/. For each spec,
`swc synth SPEC -o x.bin` and `swc verify SPEC x.bin` as whole processes, runs interleaved
(synth, verify, synth, verify, …) so that the shared machine's drift hits both alike; the
median wall time of each and their ratio (the criterion: verify ≤ 3× synth). Specs that synth
refuses on this machine are listed as refused.
Usage: python3 bench/verify.py [RUNS] [SPEC…]  (default 5 runs, every specs/*.sw)."""
import glob, os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
names = sys.argv[2:] or sorted(os.path.basename(p)[:-3] for p in glob.glob(f"{root}/specs/*.sw"))
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")


def timed(cmd):
    t = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t, r.returncode


worst = 0.0
with tempfile.TemporaryDirectory() as out:
    print(f"{'spec':<22} {'synth':>9} {'verify':>9} {'ratio':>6}   (medians of {runs} interleaved runs)")
    for name in names:
        spec = os.path.join(root, "specs", f"{name}.sw")
        ctl = f"{out}/{name}.bin"
        synth, verify = [], []
        refused = False
        for _ in range(runs):
            s, code = timed([swc, "synth", spec, "-o", ctl])
            if code != 0:
                refused = True
                break
            v, code = timed([swc, "verify", spec, ctl])
            if code != 0:
                sys.exit(f"{name}: verify failed (exit {code})")
            synth.append(s)
            verify.append(v)
        if refused:
            print(f"{name:<22} refused by synth on this machine")
            continue
        a, b = statistics.median(synth), statistics.median(verify)
        worst = max(worst, b / a)
        print(f"{name:<22} {a*1000:7.0f} ms {b*1000:7.0f} ms {b/a:6.2f}")
print(f"largest ratio {worst:.2f}")

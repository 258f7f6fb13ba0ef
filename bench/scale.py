#!/usr/bin/env python3
"""Issue 11's benchmarks: `swc synth` on large lattices with the implicit abstraction, whole
process. For each case: the median wall of RUNS runs (perf_counter around the process), the peak
RSS (GNU time's %M; Debian package `time`), and the memory estimate `swc check --json` prints
for the plan synth takes, with its ratio to the peak RSS. Stored against implicit runs are
interleaved (A B A B …) so the shared machine's drift hits both alike, and their ctrl.bin bytes
are compared.
Usage: python3 bench/scale.py [RUNS] [--big] [--wide] [--against=SWC]  (default 5; --big adds heater3 at
η = 0.0025, 1.12·10⁹ points, and the paper's second example at η/10, 7.7·10⁸ symbolic states,
one run each of 15 s to about a minute and 0.4–1.3 GB; --wide adds heater3 at η = 0.0015,
5.2·10⁹ points past 2³², one run of several minutes and about 5.7 GB; --against=SWC adds another swc
binary, e.g. one built from an older commit, to the interleaved comparison of the paper's
examples, run with its default abstraction)."""
import json, os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
args = [a for a in sys.argv[1:] if not a.startswith("--")]
runs = int(args[0]) if args else 5
big = "--big" in sys.argv
against = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--against=")), None)
wide = "--wide" in sys.argv
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")


def spec_at(out, name, old, new):
    text = open(os.path.join(root, "specs", f"{name}.sw")).read()
    assert old in text, (name, old)
    path = os.path.join(out, f"{name}_{new.split('=')[-1].strip().replace('/', '_')}.sw")
    open(path, "w").write(text.replace(old, new))
    return path


def timed(cmd):
    t = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True, check=True)
    return time.perf_counter() - t, int(r.stderr.strip().splitlines()[-1]) * 1024


def estimate(spec):
    r = subprocess.run([swc, "check", spec, "--json"], capture_output=True, text=True, check=True)
    v = json.loads(r.stdout)
    return v["memory_estimate_bytes"], v["abstraction"], v["lattice_points"]


def report(label, walls, rss, est=None):
    line = f"{label:<34} median wall {statistics.median(walls):8.3f} s   peak RSS {rss/2**20:8.1f} MiB"
    if est is not None:
        line += f"   estimate {est/2**20:8.1f} MiB ({est/rss:.2f}× RSS)"
    print(line + f"   ({len(walls)} runs)", flush=True)


with tempfile.TemporaryDirectory() as out:
    heater = os.path.join(root, "specs", "heater3.sw")
    cases = [("heater3 η = 0.025", heater, runs),
             ("heater3 η = 0.005", spec_at(out, "heater3", "eta = 0.025", "eta = 0.005"), min(runs, 3))]
    if big:
        cases.append(("heater3 η = 0.0025", spec_at(out, "heater3", "eta = 0.025", "eta = 0.0025"), 1))
        cases.append(("dwell η/10", spec_at(out, "dwell", "eta = 1/(100*sqrt(2))", "eta = 1/(1000*sqrt(2))"), 1))
    if wide:
        cases.append(("heater3 η = 0.0015", spec_at(out, "heater3", "eta = 0.025", "eta = 0.0015"), 1))
    for label, spec, n in cases:
        est, plan, points = estimate(spec)
        walls, rss = [], 0
        # `auto` takes the implicit abstraction for all of them (3-D, or stored tables past
        # 1 GiB); were it to keep the stored tables, the implicit one is asked for, with its
        # own estimate.
        force = ["--abstraction", "implicit"] if plan == "stored" else []
        if force:
            est = None
        for _ in range(n):
            w, r = timed([swc, "synth", spec, "-o", f"{out}/h.bin", *force])
            walls.append(w)
            rss = max(rss, r)
        report(f"{label} ({points:.3g} points, {'implicit' if force else plan})", walls, rss, est)
    # Stored against implicit (and the other binary), interleaved, on the paper's examples and
    # heater3.
    for name in ["boost", "dwell", "heater3"]:
        spec = os.path.join(root, "specs", f"{name}.sw")
        kinds = ("stored", "implicit") + (("against",) if against else ())
        res = {g: ([], 0) for g in kinds}
        for _ in range(runs):
            for g in res:
                cmd = [swc, "synth", spec, "-o", f"{out}/{name}_{g}.bin", "--abstraction", g]
                if g == "against":
                    cmd = [against, "synth", spec, "-o", f"{out}/{name}_{g}.bin"]
                w, r = timed(cmd)
                res[g][0].append(w)
                res[g] = (res[g][0], max(res[g][1], r))
        for g, (walls, rss) in res.items():
            report(f"{name} --abstraction {g}" if g != "against" else f"{name} {against}", walls, rss)
        same = open(f"{out}/{name}_stored.bin", "rb").read() == open(f"{out}/{name}_implicit.bin", "rb").read()
        print(f"{name}: ctrl.bin {'identical' if same else 'DIFFERENT'} for both abstractions", flush=True)
        if against:
            same = open(f"{out}/{name}_stored.bin", "rb").read() == open(f"{out}/{name}_against.bin", "rb").read()
            print(f"{name}: ctrl.bin {'identical' if same else 'DIFFERENT'} for {against}", flush=True)

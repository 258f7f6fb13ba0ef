#!/usr/bin/env python3
"""Benchmark of nonlinear modes (issue 10), on this machine's 2 cores:
- `swc check` of each nonlinear example (region proof and flow-error bound included): median
  wall time of RUNS processes;
- the abstraction of a 2-D nonlinear spec with about 10⁶ lattice points and 3 modes (the
  pendulum of specs/pendulum.sw on a finer lattice, ε = 0.1 instead of 0.15):
  median over RUNS of `swc synth --json`'s stage times (check, abstract, solve, write);
- `swc verify` against `swc synth` on a long right-hand side (issue 27): the pendulum with 1 000
  extra terms 10⁻⁵·sin(θ + k/1000) in mode `zero` (20 parenthesised groups of 50), on the
  domain [−0.08, 0.08] × [−0.2, 0.2]; the two processes interleaved, median wall of RUNS each.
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

with tempfile.TemporaryDirectory() as out:
    text = open(os.path.join(root, "specs", "pendulum.sw")).read()
    groups = " + ".join(
        "(" + " + ".join(f"0.00001*sin(theta + {k / 1000})" for k in range(g * 50, g * 50 + 50)) + ")"
        for g in range(20))
    zero = "mode zero {\n  der theta = omega\n  der omega = -g*sin(theta) - c*omega"
    assert zero in text
    text = text.replace(zero, zero + " + " + groups)
    text = text.replace("domain [-0.6, 0.6] x [-1.5, 1.5]", "domain [-0.08, 0.08] x [-0.2, 0.2]")
    text = "\n".join(l for l in text.splitlines() if not l.startswith("avoid"))
    path = os.path.join(out, "pendulum_1000.sw")
    open(path, "w").write(text)
    synth = [swc, "synth", path, "-o", f"{out}/p.bin", "--json"]
    verify = [swc, "verify", path, f"{out}/p.bin"]
    walls = {"synth": [], "verify": []}
    points = None
    for _ in range(runs):
        for name, cmd in [("synth", synth), ("verify", verify)]:
            t = time.perf_counter()
            r = subprocess.run(cmd, stdout=subprocess.PIPE, check=True, text=True)
            walls[name].append(time.perf_counter() - t)
            if name == "synth":
                points = json.loads(r.stdout)["lattice_points"]
    print(f"pendulum_1000 ({points} lattice points): median wall synth "
          f"{statistics.median(walls['synth']):.2f} s, verify {statistics.median(walls['verify']):.2f} s"
          f"   ({runs} runs each, interleaved)")

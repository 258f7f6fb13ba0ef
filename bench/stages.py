#!/usr/bin/env python3
"""Issue 34's per-stage benchmark, whole process: `swc synth SPEC -o x.bin --json` on the paper's
examples and heater3, runs interleaved (spec after spec, and with --against=SWC another binary
after each, e.g. one built from an older commit, its ctrl.bin compared byte for byte). Prints per
case the medians of the wall time (perf_counter around the process) and of the stages the
summary's `stage_seconds` reports — check (parse, lower, certify), solve (abstraction and game:
the implicit abstraction builds nothing ahead), audit (the sampled re-check of the controller
against the abstraction), write (ctrl.bin and its checksum) — the peak RSS (GNU time's %M) and
`swc check`'s memory estimate with its ratio to the peak.
Usage: python3 bench/stages.py [RUNS] [--big] [--against=SWC]  (default 9 runs; --big adds
specs/heater3.sw at η = 0.0025, 1.1·10⁹ points, 3 runs of about 30 s and 1.2 GiB each)."""
import json, os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
args = [a for a in sys.argv[1:] if not a.startswith("--")]
runs = int(args[0]) if args else 9
big = "--big" in sys.argv
against = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--against=")), None)
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")


def run(binary, spec, out):
    t = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-f", "%M", binary, "synth", spec, "-o", out, "--json"],
                       capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    rss = int(r.stderr.strip().splitlines()[-1]) * 1024
    stages = json.loads(r.stdout).get("stage_seconds", {})
    return wall, rss, stages


def ms(v):
    return f"{v * 1e3:.1f} ms" if v < 1 else f"{v:.2f} s"


with tempfile.TemporaryDirectory() as out:
    cases = [(name, os.path.join(root, "specs", f"{name}.sw"), runs)
             for name in ("boost", "dwell", "heater3")]
    if big:
        text = open(os.path.join(root, "specs", "heater3.sw")).read()
        assert "eta = 0.025" in text
        path = os.path.join(out, "heater3_0.0025.sw")
        open(path, "w").write(text.replace("eta = 0.025", "eta = 0.0025"))
        cases.append(("heater3 η = 0.0025", path, min(runs, 3)))
    binaries = [("swc", swc)] + ([("against", against)] if against else [])
    res = {(c, b): [] for c, _, _ in cases for b, _ in binaries}
    for k in range(max(n for _, _, n in cases)):
        for label, spec, n in cases:
            if k >= n:
                continue
            for b, binary in binaries:
                res[(label, b)].append(run(binary, spec, f"{out}/{b}.bin"))
            if against:
                same = open(f"{out}/swc.bin", "rb").read() == open(f"{out}/against.bin", "rb").read()
                assert same, f"{label}: ctrl.bin differs from {against}'s"
    print("| case | binary | wall | check | solve | audit | write | peak RSS | estimate |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for label, spec, n in cases:
        est = json.loads(subprocess.run([swc, "check", spec, "--json"], capture_output=True,
                                        text=True, check=True).stdout)["memory_estimate_bytes"]
        for b, binary in binaries:
            rows = res[(label, b)]
            wall = statistics.median(r[0] for r in rows)
            rss = max(r[1] for r in rows)
            st = {s: statistics.median(r[2].get(s, 0.0) for r in rows)
                  for s in ("check", "solve", "audit", "write")}
            name = "swc" if b == "swc" else against
            print(f"| {label} | {name} | {ms(wall)} | {ms(st['check'])} | {ms(st['solve'])} | "
                  f"{ms(st['audit'])} | {ms(st['write'])} | {rss / 2**20:.0f} MiB | "
                  f"{est / 2**20:.0f} MiB ({est / rss:.2f}×) |", flush=True)
    if against:
        print(f"ctrl.bin identical to {against}'s in every run")

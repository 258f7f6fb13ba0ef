#!/usr/bin/env python3
"""Issue 13's criteria: decision trees for specs/boost.sw and specs/dwell.sw. For each spec,
`swc synth SPEC -o x.tree.json` (the whole process: check, abstraction, game, tree, JSON) and
`swc synth SPEC -o x.bin` (the table alone), runs interleaved; their medians, and the difference
(what the tree costs); the trees' node counts; and the C object size (`size`, text + data) of
the controller with the table (`-o ctrl.c`) against the one with the trees (`-o ctrl.tree.c`),
both compiled with `cc -std=c99 -O2 -c`.
Usage: python3 bench/trees.py [RUNS]  (default 11)."""
import json, os, statistics, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 11
subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
swc = os.path.join(root, "target", "release", "swc")


def size(obj):
    out = subprocess.run(["size", obj], capture_output=True, text=True, check=True).stdout
    text, data = out.splitlines()[1].split()[:2]
    return int(text) + int(data)


with tempfile.TemporaryDirectory() as out:
    for spec in ("boost", "dwell"):
        path = os.path.join(root, "specs", f"{spec}.sw")
        cmds = {"table": [swc, "synth", path, "-o", f"{out}/{spec}.bin"],
                "tree": [swc, "synth", path, "-o", f"{out}/{spec}.tree.json"]}
        walls = {k: [] for k in cmds}
        for _ in range(runs):
            for k, cmd in cmds.items():
                t = time.perf_counter()
                subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
                walls[k].append(time.perf_counter() - t)
        med = {k: statistics.median(w) for k, w in walls.items()}
        v = json.load(open(f"{out}/{spec}.tree.json"))
        subprocess.run([swc, "synth", path, "-o", f"{out}/{spec}.c", "-o", f"{out}/{spec}.tree.c"],
                       stdout=subprocess.DEVNULL, check=True)
        sizes = {}
        for k in (spec, f"{spec}.tree"):
            subprocess.run(["cc", "-std=c99", "-O2", "-c", f"{out}/{k}.c", "-o", f"{out}/{k}.o"],
                           check=True)
            sizes[k] = size(f"{out}/{k}.o")
        print(f"{spec}: decision tree {v['decision']['nodes']} nodes (depth {v['decision']['depth']}), "
              f"winning tree {v['winning']['nodes']} nodes (depth {v['winning']['depth']})")
        print(f"  synth -o x.tree.json {med['tree']:.3f} s, -o x.bin {med['table']:.3f} s, "
              f"the tree {med['tree'] - med['table']:.3f} s (medians of {runs} interleaved runs)")
        print(f"  C object (text + data): table {sizes[spec]} B, trees {sizes[spec + '.tree']} B")

#!/usr/bin/env python3
"""Diff summary.json files of two directories, ignoring wall times and peak memory.
Numbers are compared as printed (exact text). Usage: jsondiff.py BASE NEW"""
import json, os, sys
IGNORE = {"wall_time_s", "total_wall_time_s", "peak_memory_bytes", "time_s", "assembly_s", "solve_s", "factor_s"}
def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in IGNORE or "time" in k: continue
            if k not in a or k not in b: out.append(f"{path}.{k}: only in {'new' if k in b else 'base'}"); continue
            walk(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b): out.append(f"{path}: length {len(a)} != {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)): walk(x, y, f"{path}[{i}]", out)
    elif repr(a) != repr(b):
        out.append(f"{path}: {a!r} != {b!r}")
base, new = sys.argv[1], sys.argv[2]
bad = 0
for f in sorted(os.listdir(base)):
    if not f.endswith(".json"): continue
    p = os.path.join(new, f)
    if not os.path.exists(p): print(f"{f}: missing in {new}"); bad += 1; continue
    out = []
    walk(json.load(open(os.path.join(base, f))), json.load(open(p)), "", out)
    print(f"{f}: {'same' if not out else str(len(out)) + ' differences'}")
    for o in out[:20]: print("   ", o)
    bad += len(out)
sys.exit(1 if bad else 0)

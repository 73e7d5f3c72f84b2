#!/usr/bin/env python
"""Compare two summary.json files (e.g. ``exotendon run --out X`` on main and on a branch): every number to 1e-12 (relative or absolute), every other
value exactly, except the keys the crosstalk work adds (emg_flags). Prints the differences.

Usage: python scripts/compare_summary_json.py BASE/summary.json NEW/summary.json [ignored.dotted.key ...]
"""
import json, math, sys

NEW_KEYS = {"emg_flags"}
def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            p = f"{path}.{k}" if path else k
            if not path and k in NEW_KEYS:
                continue
            if k not in a or k not in b:
                out.append(f"{p}: only in {'new' if k in b else 'base'}")
            else:
                walk(a[k], b[k], p, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not (a == b or math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)):
            out.append(f"{path}: {a!r} vs {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} vs {b!r}")

base, new = (json.load(open(p)) for p in sys.argv[1:3])
ignore = set(sys.argv[3:])  # e.g. settings.output.directory (the --out folder differs)
diffs = []
walk(base, new, "", diffs)
diffs = [d for d in diffs if d.split(":")[0] not in ignore]
print(f"{sys.argv[1]} vs {sys.argv[2]}: {len(diffs)} differences (to 1e-12) outside {sorted(NEW_KEYS)}")
for d in diffs:
    print("  " + d)
print("new emg_flags:", json.dumps(new.get("emg_flags")))
sys.exit(1 if diffs else 0)

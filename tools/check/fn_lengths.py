#!/usr/bin/env python3
"""Function lengths in lines, measured as the before-stop hook (/work/shared/hooks/before-stop)
does: from the `fn` line to the line where the brace depth returns to 0.
Usage: tools/check/fn_lengths.py [--min N] FILES...   e.g. $(git ls-files "*.rs")"""
import re, sys
args = sys.argv[1:]
minimum = 0
if args and args[0] == "--min":
    minimum = int(args[1]); args = args[2:]
rows = []
for f in args:
    try: lines = open(f).read().split("\n")
    except OSError: continue
    i = 0
    while i < len(lines):
        m = re.match(r"\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?fn\s+(\w+)", lines[i])
        if m and not lines[i].rstrip().endswith(";"):
            depth, started, j = 0, False, i
            while j < len(lines):
                depth += lines[j].count("{") - lines[j].count("}")
                started = started or "{" in lines[j]
                if started and depth <= 0: break
                j += 1
            rows.append((j - i + 1, f"{f}:{i+1}", m.group(5)))
            i = j + 1
        else: i += 1
rows.sort(reverse=True)
for n, loc, name in rows:
    if n >= minimum: print(f"{n:5d} {loc} fn {name}")

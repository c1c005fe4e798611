#!/usr/bin/env python3
"""The packages whose features differ between `cargo run -p mamma-cli` (or `cargo build
--workspace`) and `cargo test --workspace`: each such package, and everything above it (faer,
parry3d-f64, nalgebra), would be compiled twice. Run from the workspace root; prints
"differences: 0" when one build serves both (issue 19)."""
import re, subprocess
def tree(*args):
    out = subprocess.run(["cargo", "tree", *args, "-f", "{p} [{f}]", "--prefix", "none"],
                         capture_output=True, text=True, check=True).stdout
    d = {}
    for l in out.splitlines():
        m = re.match(r'(\S+ v\S+)(?: \([^)]*\))?(?: \(\*\))? \[(.*)\]', l.strip())
        if m: d.setdefault(m.group(1), set()).add(m.group(2))
    return d
test = tree("--workspace", "-e", "normal,build,dev")
n = 0
for name, graph in [("cargo run -p mamma-cli", tree("-p", "mamma-cli", "-e", "normal,build")),
                    ("cargo build --workspace", tree("--workspace", "-e", "normal,build"))]:
    for k in sorted(graph):
        if k in test and graph[k] != test[k]:
            print(f"{name} vs cargo test --workspace: {k}: {sorted(graph[k])} against {sorted(test[k])}")
            n += 1
print("differences:", n)

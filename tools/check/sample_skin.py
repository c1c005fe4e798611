#!/usr/bin/env python3
"""Sample the `skin` face set of a tricubic Hermite mamma mesh file (e.g. the
`deformed.mesh.json` that `mamma run` writes with `[output] mesh = true`) on an n x n grid of
xi per face, as a CSV point cloud [m] for `mamma compare --points CLOUD MESHFILE`.

Usage: sample_skin.py MESH.json OUT.csv [N=7]

The element function of local node k = i + 2j + 4l and derivative d = d1 + 2 d2 + 4 d3 is
psi_{2i+d1}(xi1) psi_{2j+d2}(xi2) psi_{2l+d3}(xi3) (docs/mesh.md, "The element"), times the
function's weight, times its dof's geometry. Check: a mesh's own samples are at 1e-14 m from
its skin by `mamma compare`."""
import json
import sys


def psi(xi):
    return [1 - 3 * xi**2 + 2 * xi**3, xi * (xi - 1) ** 2, xi**2 * (3 - 2 * xi), xi**2 * (xi - 1)]


def sample(mesh, n):
    if mesh["element"] != "hermite" or mesh["units"] != "m":
        sys.exit("sample_skin.py: a tricubic Hermite mesh file in metres is expected")
    geometry, points = mesh["geometry"], []
    for element, axis, side in mesh["face_sets"]["skin"]:
        dofs, weights = mesh["element_dofs"][element], mesh["element_weights"][element]
        free = [i for i in range(3) if i != axis]
        for ia in range(n):
            for ib in range(n):
                xi = [0.0, 0.0, 0.0]
                xi[axis], xi[free[0]], xi[free[1]] = float(side), ia / (n - 1), ib / (n - 1)
                p = [psi(x) for x in xi]
                x = [0.0, 0.0, 0.0]
                for k in range(8):
                    i, j, l = k & 1, (k >> 1) & 1, (k >> 2) & 1
                    for d in range(8):
                        d1, d2, d3 = d & 1, (d >> 1) & 1, (d >> 2) & 1
                        f = p[0][2 * i + d1] * p[1][2 * j + d2] * p[2][2 * l + d3] * weights[k * 8 + d]
                        if f != 0.0:
                            g = geometry[dofs[k * 8 + d]]
                            x = [x[c] + f * g[c] for c in range(3)]
                points.append(x)
    return points


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    n = int(sys.argv[3]) if len(sys.argv) == 4 else 7
    with open(sys.argv[1]) as fh:
        points = sample(json.load(fh), n)
    with open(sys.argv[2], "w") as fh:
        fh.write("x,y,z\n")
        for p in points:
            fh.write("%.12e,%.12e,%.12e\n" % tuple(p))
    print(len(points))


if __name__ == "__main__":
    main()

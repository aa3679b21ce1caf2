#!/usr/bin/python3
# orbital-cube.py OUT.cube: the example Gaussian cube of docs/convert.md.
# A hydrogen 3d_z2 orbital's density |psi|^2 (atomic units, Bohr) on a grid whose axes are tilted, with the
# nucleus at the origin: a Gaussian cube as quantum chemistry codes write them.
import numpy as np, sys
n = 64
a = np.array([[0.42, 0.0, 0.0], [0.12, 0.40, 0.0], [0.0, 0.10, 0.41]])  # tilted steps, Bohr
origin = -0.5 * (n - 1) * a.sum(axis=0)
with open(sys.argv[1], "w") as f:
    f.write("hydrogen 3d_z2 orbital density\n|psi|^2 in atomic units\n")
    f.write("%5d %12.6f %12.6f %12.6f\n" % (1, *origin))
    for v in a:
        f.write("%5d %12.6f %12.6f %12.6f\n" % (n, *v))
    f.write("%5d %12.6f %12.6f %12.6f %12.6f\n" % (1, 1.0, 0, 0, 0))
    vals = []
    for i in range(n):
        for j in range(n):
            for k in range(n):
                p = origin + i * a[0] + j * a[1] + k * a[2]
                r = np.linalg.norm(p)
                psi = (3 * p[2] ** 2 - r * r) * np.exp(-r / 3)
                vals.append(psi * psi)
    for i in range(0, len(vals), 6):
        f.write(" ".join("%13.5e" % v for v in vals[i:i + 6]) + "\n")

#!/usr/bin/env python3
"""Writes the paths nik's recipe was *not* chosen on (issue 10): a helix, a
lemniscate and a square for `sim` and `real`, 400 points each, as
`nik eval --path FILE` CSVs (header x,y,z, metres) in docs/paths/.

Each sits where the arm's SPEC paths sit (same centre and plane), so it is
reachable, but has a shape none of them has: the helix leaves the plane,
the lemniscate crosses itself, the square has right-angle corners.

    python3 scripts/own-paths.py            # rewrites docs/paths/*.csv
"""
import math
import os

N = 400
OUT = os.path.join(os.path.dirname(__file__), "..", "docs", "paths")

# centre, in-plane unit vectors u and v, normal w, size (metres)
ARMS = {
    "sim": ((0.0, 0.28, 0.02), (1, 0, 0), (0, 0, 1), (0, 1, 0), 0.07),
    "real": ((0.06, -0.06, 0.25), (1, 0, 0), (0, 1, 0), (0, 0, 1), 0.045),
}


def at(c, u, v, w, a, b, h=0.0):
    return tuple(c[i] + a * u[i] + b * v[i] + h * w[i] for i in range(3))


def helix(c, u, v, w, s):
    # Three turns of radius s, rising 0.6 s along the plane's normal.
    pts = []
    for k in range(N):
        t = k / (N - 1)
        phi = 2 * math.pi * 3 * t
        pts.append(at(c, u, v, w, s * math.cos(phi), s * math.sin(phi), 0.6 * s * (t - 0.5)))
    return pts


def lemniscate(c, u, v, w, s):
    # Bernoulli's lemniscate, half-width 1.2 s.
    pts = []
    for k in range(N):
        t = 2 * math.pi * k / N
        d = 1 + math.sin(t) ** 2
        pts.append(at(c, u, v, w, 1.2 * s * math.cos(t) / d, 1.2 * s * math.sin(t) * math.cos(t) / d))
    return pts


def square(c, u, v, w, s):
    # Side 1.6 s, points evenly spaced by arc length, starting at a corner.
    corners = [(-0.8 * s, -0.8 * s), (0.8 * s, -0.8 * s), (0.8 * s, 0.8 * s), (-0.8 * s, 0.8 * s)]
    pts = []
    for k in range(N):
        q = 4 * k / N
        i, f = int(q), q - int(q)
        (a0, b0), (a1, b1) = corners[i], corners[(i + 1) % 4]
        pts.append(at(c, u, v, w, a0 + f * (a1 - a0), b0 + f * (b1 - b0)))
    return pts


def main():
    os.makedirs(OUT, exist_ok=True)
    for arm, (c, u, v, w, s) in ARMS.items():
        for name, shape in (("helix", helix), ("lemniscate", lemniscate), ("square", square)):
            path = os.path.join(OUT, f"{arm}-{name}.csv")
            with open(path, "w") as f:
                f.write("x,y,z\n")
                for p in shape(c, u, v, w, s):
                    f.write(",".join(f"{x:.9f}" for x in p) + "\n")
            print(path)


if __name__ == "__main__":
    main()

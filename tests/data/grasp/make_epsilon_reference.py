#!/usr/bin/env python3
"""Independent reference for tests/grasp: the epsilon of one three-contact grasp.

Builds the contact wrenches (8-edge friction cones, torques about the centre divided by the
characteristic length, the tangent rule documented in grasp/grasp_quality.h) and finds the
wrench hull's facets by brute force, without Qhull: every 6-subset of the wrenches spans a
hyperplane n.x = 1; it supports the hull when no wrench lies beyond it, and epsilon is the
smallest 1/|n| over the supporting ones; a facet with every wrench beyond it would put
the origin outside (no force closure). Pure Python, exact enough in
floating point; takes about a minute. Writes epsilon_reference.json next to this file.
"""
import itertools
import json
import math
import os

CENTER = (0.01, -0.005, 0.002)
SCALE = 0.04
EDGES = 8
CONTACTS = [  # point (m), outward normal, friction
    ((0.05, -0.005, 0.002), (1.0, 0.0, 0.0), 0.5),
    ((-0.01, 0.0296, 0.012), (-0.5, 0.8, 0.25), 0.6),
    ((-0.008, -0.038, -0.01), (-0.45, -0.83, -0.3), 0.4),
]


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def unit(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a]


def wrenches():
    out = []
    for point, normal, mu in CONTACTS:
        push = [-x for x in unit(normal)]
        helper = (1.0, 0.0, 0.0) if abs(push[0]) < 0.9 else (0.0, 1.0, 0.0)
        t1 = unit(cross(push, helper))
        t2 = cross(push, t1)
        lever = [x / SCALE for x in sub(point, CENTER)]
        for k in range(EDGES):
            angle = 2.0 * math.pi * k / EDGES
            force = [p + mu * (math.cos(angle) * a + math.sin(angle) * b)
                     for p, a, b in zip(push, t1, t2)]
            out.append(force + cross(lever, force))
    return out


def solve(rows):
    """Solves rows . n = 1 (6x6) by Gaussian elimination with pivoting; None if singular."""
    m = [list(r) + [1.0] for r in rows]
    for c in range(6):
        p = max(range(c, 6), key=lambda r: abs(m[r][c]))
        if abs(m[p][c]) < 1e-10:
            return None
        m[c], m[p] = m[p], m[c]
        for r in range(6):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [m[r][6] / m[r][r] for r in range(6)]


def main():
    w = wrenches()
    best = math.inf
    for subset in itertools.combinations(range(len(w)), 6):
        n = solve([w[i] for i in subset])
        if n is None:
            continue
        side = [sum(a * b for a, b in zip(n, x)) for x in w]
        if all(s <= 1.0 + 1e-9 for s in side):
            best = min(best, 1.0 / math.sqrt(sum(a * a for a in n)))
        elif all(s >= 1.0 - 1e-9 for s in side):
            raise SystemExit("the origin is outside the hull: no force closure")
    out = {
        "center_m": CENTER, "torque_scale_m": SCALE, "cone_edges": EDGES,
        "contacts": [{"point_m": p, "normal": n, "friction": mu} for p, n, mu in CONTACTS],
        "epsilon": best,
    }
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "epsilon_reference.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(path, best)


if __name__ == "__main__":
    main()

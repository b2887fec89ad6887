#!/usr/bin/env python3
"""Writes the phantom surfaces shipped in config/phantoms/ (closed, manifold, outward-oriented
triangle meshes in metres, z up, resting on z = 0):

  sponge.off  a 60 x 40 x 20 mm block
  kidney.off  a kidney-like bean, about 110 x 60 x 35 mm, with a flattened base
  brain.off   a brain-like slab, about 90 x 70 x 25 mm, gently bumpy top, flat base

Usage: make_phantoms.py [OUTPUT_DIR]   (default: config/phantoms next to this repository's deploy/)
Python 3 standard library only; the output is deterministic (tests regenerate and compare).
"""
import math
import os
import sys

EDGE_M = 0.004  # target surface edge length (the kidney uses KIDNEY_EDGE_M)
KIDNEY_EDGE_M = 0.005  # coarser: its default mesh is the ~5k-element tracker model


def write_off(path, vertices, triangles):
    vol = signed_volume(vertices, triangles)
    if vol < 0:  # keep the surface outward-oriented
        triangles = [(a, c, b) for (a, b, c) in triangles]
    with open(path, "w", newline="\n") as f:
        f.write("OFF\n# tissuetrack phantom, metres, z up; written by deploy/phantoms/make_phantoms.py\n")
        f.write("%d %d 0\n" % (len(vertices), len(triangles)))
        for (x, y, z) in vertices:
            f.write("%.7f %.7f %.7f\n" % (x + 0.0, y + 0.0, z + 0.0))
        for (a, b, c) in triangles:
            f.write("3 %d %d %d\n" % (a, b, c))


def signed_volume(v, tris):
    s = 0.0
    for (a, b, c) in tris:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = v[a], v[b], v[c]
        s += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return s / 6.0


def block(size, edge):
    """Axis-aligned box [0,sx] x [0,sy] x [0,sz] with a regular grid on each face, centred in x, y."""
    n = [max(1, round(s / edge)) for s in size]
    index = {}
    verts = []

    def vid(i, j, k):
        key = (i, j, k)
        if key not in index:
            index[key] = len(verts)
            verts.append((size[0] * (i / n[0] - 0.5), size[1] * (j / n[1] - 0.5), size[2] * k / n[2]))
        return index[key]

    tris = []
    centre = (0.0, 0.0, size[2] / 2)
    for axis in range(3):
        u, w = [a for a in range(3) if a != axis]
        for side in (0, n[axis]):
            for a in range(n[u]):
                for b in range(n[w]):
                    q = []
                    for (da, db) in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        ijk = [0, 0, 0]
                        ijk[axis], ijk[u], ijk[w] = side, a + da, b + db
                        q.append(vid(*ijk))
                    for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
                        if not outward(verts, t, centre):
                            t = (t[0], t[2], t[1])
                        tris.append(t)
    return verts, tris


def outward(v, t, centre):
    a, b, c = v[t[0]], v[t[1]], v[t[2]]
    e1 = [b[i] - a[i] for i in range(3)]
    e2 = [c[i] - a[i] for i in range(3)]
    nrm = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
    d = [(a[i] + b[i] + c[i]) / 3 - centre[i] for i in range(3)]
    return sum(nrm[i] * d[i] for i in range(3)) > 0


def resample(points, spacing):
    """Points along a polyline at about `spacing` (metric), keeping both ends."""
    lengths = [0.0]
    for p, q in zip(points, points[1:]):
        lengths.append(lengths[-1] + math.dist(p, q))
    total = lengths[-1]
    n = max(1, round(total / spacing))
    out = []
    j = 0
    for i in range(n + 1):
        target = total * i / n
        while j + 1 < len(lengths) - 1 and lengths[j + 1] < target:
            j += 1
        seg = lengths[j + 1] - lengths[j]
        t = 0.0 if seg == 0 else min(1.0, max(0.0, (target - lengths[j]) / seg))
        out.append(tuple(points[j][k] + t * (points[j + 1][k] - points[j][k]) for k in range(2)))
    return out


def dome(outline, profile, radius_scale, edge, lift=None):
    """A closed surface swept from a profile (s, z) over a star-shaped outline.

    outline(phi) -> r in metres (outline at s = 1); profile: (s, z) polyline from the top pole
    (s = 0) to the bottom pole (s = 0, z = 0); radius_scale (the largest outline radius) converts
    s to metres for the ring spacing. Ring vertices are spaced evenly in outline arc length.
    lift(x, y, z) -> extra z (bumps) applied to every vertex.
    """
    n_table = 4000
    phis = [2 * math.pi * i / n_table for i in range(n_table + 1)]
    pts = [(outline(p) * math.cos(p), outline(p) * math.sin(p)) for p in phis]
    arc = [0.0]
    for p, q in zip(pts, pts[1:]):
        arc.append(arc[-1] + math.dist(p, q))
    perimeter = arc[-1]

    def phi_at(frac):  # outline angle at a fraction of the perimeter
        target = frac * perimeter
        lo, hi = 0, n_table
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if arc[mid] <= target:
                lo = mid
            else:
                hi = mid
        seg = arc[hi] - arc[lo]
        t = 0.0 if seg == 0 else (target - arc[lo]) / seg
        return phis[lo] + t * (phis[hi] - phis[lo])

    metric = [(s * radius_scale, z) for (s, z) in profile]
    samples = resample(metric, edge)
    rings = []  # lists of (perimeter fraction, vertex id)
    verts = []
    for (sm, z) in samples:
        s = sm / radius_scale
        n = 1 if s < 1e-9 else max(6, round(perimeter * s / edge))
        ring = []
        for j in range(n):
            frac = j / n
            phi = phi_at(frac)
            r = outline(phi) * s
            x, y = r * math.cos(phi), r * math.sin(phi)
            zz = z + (lift(x, y, z) if lift else 0.0)
            ring.append((frac, len(verts)))
            verts.append((x, y, zz))
        rings.append(ring)
    tris = []
    for A, B in zip(rings, rings[1:]):
        na, nb = len(A), len(B)
        i = j = 0
        while i < na or j < nb:
            step_a = j == nb or (i < na and (i + 1) / na < (j + 1) / nb)
            if step_a:
                t = (A[i % na][1], B[j % nb][1], A[(i + 1) % na][1])
                i += 1
            else:
                t = (A[i % na][1], B[j % nb][1], B[(j + 1) % nb][1])
                j += 1
            if len(set(t)) == 3:
                tris.append(t)
    return verts, tris


def superellipse_profile(p, q, top_m, s_base, n=2000):
    """Side profile |s|^p + |(z - zc)/b|^q = 1 cut flat at z = 0 where s = s_base; top at top_m."""
    b = top_m / (1 + (1 - s_base ** p) ** (1 / q))
    zc = top_m - b
    pts = []
    for i in range(n + 1):
        th = math.pi * i / n
        s = abs(math.sin(th)) ** (2 / p)
        c = math.cos(th)
        z = zc + b * math.copysign(abs(c) ** (2 / q), c)
        if z <= 0:
            break
        pts.append((s, z))
    pts.append((s_base, 0.0))
    for i in range(1, 201):  # the flat base back to the centre
        pts.append((s_base * (1 - i / 200), 0.0))
    return pts, zc, b


def ellipse_r(a, b, phi):
    return a * b / math.hypot(b * math.cos(phi), a * math.sin(phi))


def kidney():
    # Bean outline: ellipse 55 x 34 mm with the hilum indentation on the +y side.
    def outline(phi):
        d = math.atan2(math.sin(phi - math.pi / 2), math.cos(phi - math.pi / 2))
        return ellipse_r(0.055, 0.034, phi) * (1 - 0.30 * math.exp(-(d / 0.45) ** 2))
    profile, _, _ = superellipse_profile(2.0, 2.0, 0.035, 0.70)
    return dome(outline, profile, 0.055, KIDNEY_EDGE_M)


def brain():
    def outline(phi):
        return ellipse_r(0.045, 0.035, phi) * (1 + 0.02 * math.cos(3 * phi))
    profile, zc, b = superellipse_profile(4.0, 2.0, 0.025 - 0.0012, 0.85)

    def lift(x, y, z):
        w = max(0.0, (z - zc) / b) ** 2  # bumps fade out towards the rim, none on the base
        return 0.0012 * w * math.sin(2 * math.pi * x / 0.018) * math.sin(2 * math.pi * y / 0.015)
    return dome(outline, profile, 0.045 * 1.02, EDGE_M, lift)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "..", "config", "phantoms")
    os.makedirs(out, exist_ok=True)
    for name, (v, t) in (("sponge", block((0.060, 0.040, 0.020), EDGE_M)), ("kidney", kidney()), ("brain", brain())):
        write_off(os.path.join(out, name + ".off"), v, t)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Which of a real flight's UWB links its obstacles block, in 3-D and in 2-D, and what the real TDOA
residuals do when they are (issue 19, docs/real_flights.md "The twin with channel=fitted as well").

  link_blocking.py --flight DIR/util-flights/const3-tdoa2-obs-log1 [--json OUT]

Per TDOA sample while airborne (truth z > 0.3 m), the tag at p + R(q) lever (util-flights.md), the
residual r = tdoa_m - (|tag - a_B| - |tag - a_A|) against Vicon. Each link (tag-A, tag-B, A-B) is tested
against obstacles.csv's prisms (footprint x [z_bottom, z_top]) the way the channel does
(src/radio/channel/channel.cpp segment_meets_prism: the segment's interval at the prism's heights,
then the 2-D test of that sub-segment), and against the footprints alone (the 2-D test). Prints per
anchor the share of its tag links blocked and by what, and per pair the residual's median and MAD-sigma
with no link blocked and with the tag-A or tag-B link blocked (3-D). Reads the flight only; writes
nothing but --json.
"""
import argparse
import csv
import json
import math
import os

import numpy as np

LEVER = np.array([-0.01245, 0.00127, 0.0908])  # util-flights.md: tag = p + R(q) lever
AIRBORNE_Z = 0.3


def read(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        return head, [row for row in r]


def rotate(q, v):
    x, y, z, w = q
    # Hamilton quaternion (x, y, z, w), body -> world.
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return R @ v


def cross(o, p, q):
    return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])


def on_seg(a, b, p):
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def seg_x(a, b, c, d):
    d1, d2, d3, d4 = cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return ((d1 == 0 and on_seg(c, d, a)) or (d2 == 0 and on_seg(c, d, b)) or (d3 == 0 and on_seg(a, b, c))
            or (d4 == 0 and on_seg(a, b, d)))


def inside(ring, p):
    ins = False
    for k in range(len(ring) - 1):
        c, d = ring[k], ring[k + 1]
        if (c[1] > p[1]) != (d[1] > p[1]) and p[0] < c[0] + (p[1] - c[1]) * (d[0] - c[0]) / (d[1] - c[1]):
            ins = not ins
    return ins


def meets_2d(ring, a, b):
    return any(seg_x(a, b, ring[k], ring[k + 1]) for k in range(len(ring) - 1)) or inside(ring, a) or inside(ring, b)


def meets_prism(ob, a, b):
    lo, hi = 0.0, 1.0
    dz = b[2] - a[2]
    if dz == 0:
        if not (ob["zb"] <= a[2] <= ob["zt"]):
            return False
    else:
        t1, t2 = (ob["zb"] - a[2]) / dz, (ob["zt"] - a[2]) / dz
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
        if lo > hi:
            return False
    p = (a[0] + lo * (b[0] - a[0]), a[1] + lo * (b[1] - a[1]))
    q = (a[0] + hi * (b[0] - a[0]), a[1] + hi * (b[1] - a[1]))
    return meets_2d(ob["ring"], p, q)


def blocker(obstacles, a, b, three_d):
    # The channel's rule for several: the most obstructive material decides; here we name them all.
    hit = [o["name"] for o in obstacles if (meets_prism(o, a, b) if three_d else meets_2d(o["ring"], a, b))]
    return "+".join(hit) if hit else ""


def mad_sigma(x):
    x = np.asarray(x)
    if len(x) == 0:
        return float("nan")
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--flight", required=True)
    ap.add_argument("--json")
    a = ap.parse_args()
    d = a.flight
    _, an = read(os.path.join(d, "anchors.csv"))
    anchors = {int(r[0]): np.array([float(r[1]), float(r[2]), float(r[3])]) for r in an}
    obstacles = []
    _, ob = read(os.path.join(d, "obstacles.csv"))
    for r in ob:
        if not obstacles or obstacles[-1]["name"] != r[0]:
            obstacles.append({"name": r[0], "ring": [], "zb": float(r[4]), "zt": float(r[5])})
        obstacles[-1]["ring"].append((float(r[2]), float(r[3])))
    for o in obstacles:
        o["ring"].append(o["ring"][0])
    _, gt = read(os.path.join(d, "gt_pose.csv"))
    g = np.array([[float(v) for v in r] for r in gt])
    _, td = read(os.path.join(d, "tdoa.csv"))
    rows = []
    for r in td:
        t, ia, ib, m = float(r[0]), int(r[1]), int(r[2]), float(r[3])
        if t < g[0, 0] or t > g[-1, 0]:
            continue
        p = np.array([np.interp(t, g[:, 0], g[:, k]) for k in (1, 2, 3)])
        if p[2] <= AIRBORNE_Z:
            continue
        q = np.array([np.interp(t, g[:, 0], g[:, k]) for k in (4, 5, 6, 7)])
        q /= np.linalg.norm(q)
        tag = p + rotate(q, LEVER)
        A, B = anchors[ia], anchors[ib]
        model = np.linalg.norm(tag - B) - np.linalg.norm(tag - A)
        if abs(m) > np.linalg.norm(A - B):
            continue
        rows.append((ia, ib, m - model, tuple(tag)))
    out = {"anchors": {}, "pairs": {}}
    print(f"{os.path.basename(d)}: {len(rows)} airborne TDOA samples\n")
    print("| anchor | z [m] | tag links blocked, 3-D | 2-D (footprints) |")
    print("|---|---|---|---|")
    per = {}
    for ia, ib, res, tag in rows:
        for k in (ia, ib):
            per.setdefault(k, [])
    cache = {}

    def blk(k, tag, three):
        key = (k, tag, three)
        if key not in cache:
            cache[key] = blocker(obstacles, tag, tuple(anchors[k]), three)
        return cache[key]

    for k in sorted(per):
        tags = [tag for ia, ib, res, tag in rows if k in (ia, ib)]
        s3, s2 = {}, {}
        for tag in tags:
            b3, b2 = blk(k, tag, True), blk(k, tag, False)
            if b3:
                s3[b3] = s3.get(b3, 0) + 1
            if b2:
                s2[b2] = s2.get(b2, 0) + 1
        f3 = ", ".join(f"{m} {n / len(tags):.2f}" for m, n in sorted(s3.items())) or "0"
        f2 = ", ".join(f"{m} {n / len(tags):.2f}" for m, n in sorted(s2.items())) or "0"
        out["anchors"][k] = {"z_m": float(anchors[k][2]), "blocked_3d": {m: n / len(tags) for m, n in s3.items()},
                             "blocked_2d": {m: n / len(tags) for m, n in s2.items()}}
        print(f"| {k} | {anchors[k][2]:.2f} | {f3} | {f2} |")
    print("\nResidual per pair A-B (m), split by the 3-D state of the tag's links (A-B anchor link: "
          "blocked share in brackets)\n")
    print("| pair | n | no link blocked: n, median, MAD-σ | tag-A blocked: n, median, MAD-σ | tag-B blocked: n, median, MAD-σ |")
    print("|---|---|---|---|---|")
    pairs = sorted({(ia, ib) for ia, ib, _, _ in rows}, key=lambda x: -sum(1 for r in rows if (r[0], r[1]) == x))
    for ia, ib in pairs:
        sel = [(res, tag) for x, y, res, tag in rows if (x, y) == (ia, ib)]
        aa = blocker(obstacles, tuple(anchors[ia]), tuple(anchors[ib]), True)
        clean, ba, bb = [], {}, {}
        for res, tag in sel:
            xa, xb = blk(ia, tag, True), blk(ib, tag, True)
            if not xa and not xb and not aa:
                clean.append(res)
            if xa:
                ba.setdefault(xa, []).append(res)
            if xb:
                bb.setdefault(xb, []).append(res)

        def fmt(v):
            return f"{len(v)}, {np.median(v):+.3f}, {mad_sigma(v):.3f}" if v else "0"

        fa = "; ".join(f"{m}: {fmt(v)}" for m, v in sorted(ba.items())) or "0"
        fb = "; ".join(f"{m}: {fmt(v)}" for m, v in sorted(bb.items())) or "0"
        print(f"| {ia}-{ib}{' (A-B ' + aa + ')' if aa else ''} | {len(sel)} | {fmt(clean)} | {fa} | {fb} |")
        out["pairs"][f"{ia}-{ib}"] = {
            "n": len(sel), "anchor_link": aa,
            "clean": {"n": len(clean), "median_m": float(np.median(clean)) if clean else None, "mad_sigma_m": mad_sigma(clean)},
            "a_blocked": {m: {"n": len(v), "median_m": float(np.median(v)), "mad_sigma_m": mad_sigma(v)} for m, v in ba.items()},
            "b_blocked": {m: {"n": len(v), "median_m": float(np.median(v)), "mad_sigma_m": mad_sigma(v)} for m, v in bb.items()}}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()

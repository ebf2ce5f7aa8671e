#!/usr/bin/env python3
"""scripts/check_analysis.py — an independent re-computation of `periscope analyze`'s head vs
robot pair (Ψ per axis and τ per axis) from a run folder, in plain Python (no numpy), to check
the C++ analysis against. Definitions: docs/analysis.md.

usage: scripts/check_analysis.py RUN_DIR [qw qx qy qz]   (R_base_hmd, default the head mapping)
"""
import bisect
import csv
import math
import sys


def read_poses(path):
    rows = []
    with open(path) as f:
        for r in csv.DictReader(f):
            rows.append((int(r["time_ns"]), [float(r[k]) for k in ("x_mm", "y_mm", "z_mm")],
                         [float(r[k]) for k in ("qw", "qx", "qy", "qz")]))
    out = []
    for t, p, q in rows:  # a repeated time keeps the later row
        if out and out[-1][0] == t:
            out[-1] = (t, p, q)
        else:
            out.append((t, p, q))
    return out


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return [aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw]


def qconj(q):
    return [q[0], -q[1], -q[2], -q[3]]


def qnorm(q):
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def qrot(q, v):
    return qmul(qmul(q, [0.0] + list(v)), qconj(q))[1:]


def slerp(a, b, f):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = [-c for c in b], -d
    if d > 0.9995:
        return qnorm([x + f * (y - x) for x, y in zip(a, b)])
    th = math.acos(d)
    s = math.sin(th)
    return [(math.sin((1 - f) * th) * x + math.sin(f * th) * y) / s for x, y in zip(a, b)]


def matrix(q):
    w, x, y, z = qnorm(q)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def operator_angles(q):  # R = Ry(yaw) Rx(pitch) Rz(roll): (roll, pitch, yaw) in degrees
    R = matrix(q)
    sp = max(-1.0, min(1.0, -R[1][2]))
    if abs(sp) > 1 - 1e-12:
        return 0.0, math.degrees(math.asin(sp)), math.degrees(math.atan2(-R[2][0], R[0][0]))
    return (math.degrees(math.atan2(R[1][0], R[1][1])), math.degrees(math.asin(sp)),
            math.degrees(math.atan2(R[0][2], R[2][2])))


def unwrap(v):
    out = [v[0]]
    for x in v[1:]:
        out.append(x - 360.0 * round((x - out[-1]) / 360.0))
    return out


def trace(poses):
    t = [p[0] * 1e-9 for p in poses]
    axes = [[p[1][i] for p in poses] for i in range(3)]
    ang = [operator_angles(p[2]) for p in poses]
    axes += [unwrap([a[i] for a in ang]) for i in range(3)]
    return t, axes


def interp(ts, vs, q):
    out = []
    for t in q:
        k = min(max(bisect.bisect_right(ts, t) - 1, 0), len(ts) - 2)
        out.append(vs[k] + (t - ts[k]) * (vs[k + 1] - vs[k]) / (ts[k + 1] - ts[k]))
    return out


def delay(a, b, dt, max_lag_s=1.0):
    n = len(a)
    L = max(2, min(int(round(max_lag_s / dt)), n // 2))
    ma, mb = sum(a) / n, sum(b) / n
    a = [x - ma for x in a]
    b = [x - mb for x in b]
    r = []
    for k in range(-L, L + 1):
        i0, i1 = max(0, -k), min(n, n - k)
        xa, xb = a[i0:i1], b[i0 + k:i1 + k]
        m = len(xa)
        sa, sb = sum(xa), sum(xb)
        va = sum(x * x for x in xa) - sa * sa / m
        vb = sum(x * x for x in xb) - sb * sb / m
        cov = sum(x * y for x, y in zip(xa, xb)) - sa * sb / m
        r.append(cov / math.sqrt(va * vb) if va > 0 and vb > 0 else 0.0)
    p = max(range(len(r)), key=lambda i: r[i])
    frac = 0.0
    if 0 < p < len(r) - 1:
        al, be, ga = r[p - 1], r[p], r[p + 1]
        den = al - 2 * be + ga
        if den < 0:
            frac = max(-0.5, min(0.5, 0.5 * (al - ga) / den))
    return (p - L + frac) * dt, r[p]


def main():
    run = sys.argv[1]
    R = [float(x) for x in sys.argv[2:6]] if len(sys.argv) >= 6 else None
    if R is None:  # x_base = -z_hmd, y_base = -x_hmd, z_base = y_hmd, as a quaternion
        R = [0.5, 0.5, -0.5, -0.5]
    R = qnorm(R)
    Ri = qconj(R)
    head = read_poses(run + "/head_pose.csv")
    robot = [(t, qrot(Ri, p), qnorm(qmul(qmul(Ri, q), R))) for t, p, q in read_poses(run + "/robot_state.csv")]
    # K: the sign-aligned mean of head⁻¹ · robot at the head's times inside the robot's span.
    rt = [p[0] for p in robot]
    inside = [h for h in head if rt[0] <= h[0] <= rt[-1]]
    acc = [0.0] * 4
    for i, (t, _, q) in enumerate(inside):
        k = min(max(bisect.bisect_right(rt, t) - 1, 0), len(rt) - 2)
        f = (t - rt[k]) / (rt[k + 1] - rt[k])
        d = qmul(qconj(q), slerp(robot[k][2], robot[k + 1][2], f))
        if i > 0 and sum(x * y for x, y in zip(d, acc)) < 0:
            d = [-c for c in d]
        acc = [x + y for x, y in zip(acc, d)]
    K = qnorm(acc)
    robot = [(t, p, qnorm(qmul(q, qconj(K)))) for t, p, q in robot]
    th, ah = trace(head)
    tr, ar = trace(robot)
    times = [t for t in th if tr[0] <= t <= tr[-1]]
    ref = [interp(th, v, times) for v in ah]
    fol = [interp(tr, v, times) for v in ar]
    for i in range(3):  # position offsets: the mean difference
        off = sum(x - y for x, y in zip(ref[i], fol[i])) / len(times)
        fol[i] = [y + off for y in fol[i]]
    names = ["x", "y", "z", "roll", "pitch", "yaw"]
    total = 0.0
    grid = []
    t = times[0]
    i = 0
    while times[0] + i / 250.0 <= times[-1]:
        grid.append(min(times[-1], times[0] + i / 250.0))
        i += 1
    for a in range(6):
        psi = sum(0.5 * (times[j + 1] - times[j]) * (abs(ref[a][j + 1] - fol[a][j + 1]) + abs(ref[a][j] - fol[a][j]))
                  for j in range(len(times) - 1))
        total += psi
        d, r = delay(interp(th, ah[a], grid), interp(tr, ar[a], grid), 1 / 250.0)
        print(f"{names[a]:5s} psi {psi:10.3f}  tau {d * 1e3:7.2f} ms  r {r:.4f}")
    print(f"total psi {total:.3f}")


if __name__ == "__main__":
    main()

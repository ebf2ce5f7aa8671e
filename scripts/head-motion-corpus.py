#!/usr/bin/env python3
"""scripts/head-motion-corpus.py — converts public recordings of real people's head motion in an
HMD into the pose logs `periscope predict --log` reads, split by user into a tuning part and a
held-out part, and measures what the streams look like (rate, jitter, gaps, q/-q flips, glitches).

Source (the only one reachable from the development machine with timestamped quaternions at an
HMD application's rate; docs/prediction.md lists what else was looked at):
  Corbillon, De Simone, Simon, Frossard, "Dynamic Adaptive Streaming for Multi-Viewpoint
  Omnidirectional Videos", ACM MMSys'18: the raw navigation traces of four users watching a
  multi-viewpoint 360 video in an HMD (rawNavigationTrace/userN_quaternion.txt: `timestamp
  viewpoint w x y z`, seconds, Unity's frame, the convention of their MMSys'17 dataset).
  https://github.com/xmar/MultiViewpoint360_MMSys18  (MIT licence, (c) 2018 Xavier Corbillon)
The traces are 1.2-1.8 MB each, so they stay out of git: give the script a clone of that
repository (or its bare git directory, or the rawNavigationTrace folder), or --download.

The samples are written as logged: sign flips, repeated poses and glitches are kept (they are
what the predictor has to survive); only a repeated or backwards timestamp is dropped (the log
format needs increasing time), and counted. Position is zero (the traces hold orientation only).
The frame is Unity's (left-handed); angular errors do not depend on it.

usage: scripts/head-motion-corpus.py SOURCE OUT_DIR        (writes OUT_DIR/{tuning,heldout}/*.csv)
       scripts/head-motion-corpus.py --download OUT_DIR
       scripts/head-motion-corpus.py --stats SOURCE        (the stream properties, per user)
       scripts/head-motion-corpus.py --inject-glitch IN.csv OUT.csv T_S
           (a copy of a pose log with a tracking glitch shaped like user 4's at T_S seconds: for
           0.3 s every sample is turned 43-126 deg about a random axis, the turn redrawn on about
           half the frames; seeded, so the same file every time. For tuning a glitch rule on the
           tuning users without looking at the held-out ones.)
"""
import math
import os
import random
import subprocess
import sys
import urllib.request

REPO_URL = "https://github.com/xmar/MultiViewpoint360_MMSys18"
RAW_URL = "https://raw.githubusercontent.com/xmar/MultiViewpoint360_MMSys18/master/"
TRACE = "rawNavigationTrace/user{}_quaternion.txt"
# Fixed by user, never by sample: tuning looks only at these users.
TUNING_USERS = (1, 2)
HELDOUT_USERS = (3, 4)
# A step faster than this is no head motion (peak head speeds are ~600-800 deg/s, see
# docs/prediction.md); counted here as a glitch to describe the stream, not removed.
GLITCH_DEG_S = 1500.0
GAP_S = 0.05


def read_source(source, user):
    """The text of one user's trace from a folder, a clone, a bare git dir or the web."""
    name = TRACE.format(user)
    if source is None:
        with urllib.request.urlopen(RAW_URL + name, timeout=60) as r:
            return r.read().decode()
    for candidate in (os.path.join(source, name), os.path.join(source, os.path.basename(name))):
        if os.path.isfile(candidate):
            with open(candidate) as f:
                return f.read()
    try:
        return subprocess.run(["git", "--git-dir", source, "show", "HEAD:" + name], check=True,
                              capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        sys.exit(f"head-motion-corpus: {source}: no {name} (a clone of {REPO_URL}?): {e}")


def parse(text, what):
    """[(time_s, (w, x, y, z))] in file order; a malformed line is an error naming it."""
    lines = text.splitlines()
    if not lines or lines[0].split() != ["timestamp", "viewpoint", "w", "x", "y", "z"]:
        sys.exit(f"head-motion-corpus: {what}: line 1: expected 'timestamp viewpoint w x y z'")
    out = []
    for n, line in enumerate(lines[1:], start=2):
        f = line.split()
        if not f:
            continue
        try:
            t, q = float(f[0]), tuple(float(v) for v in f[2:6])
        except ValueError:
            sys.exit(f"head-motion-corpus: {what}: line {n}: not numbers: {line!r}")
        norm = math.sqrt(sum(v * v for v in q))
        if len(q) != 4 or not all(math.isfinite(v) for v in (t, *q)) or abs(norm - 1) > 1e-3:
            sys.exit(f"head-motion-corpus: {what}: line {n}: bad sample: {line!r}")
        out.append((t, tuple(v / norm for v in q)))
    return out


def increasing(samples):
    """The samples with a repeated or backwards time dropped, and how many were."""
    out = []
    for s in samples:
        if not out or s[0] > out[-1][0]:
            out.append(s)
    return out, len(samples) - len(out)


def angle_deg(a, b):
    dot = abs(sum(x * y for x, y in zip(a, b)))
    return math.degrees(2.0 * math.acos(min(1.0, dot)))


def percentile(sorted_values, p):
    return sorted_values[min(len(sorted_values) - 1, int(p / 100.0 * len(sorted_values)))]


def stats(user, samples, dropped):
    dts = [b[0] - a[0] for a, b in zip(samples, samples[1:])]
    steps = [(angle_deg(a[1], b[1]), b[0] - a[0]) for a, b in zip(samples, samples[1:])]
    flips = sum(1 for a, b in zip(samples, samples[1:])
                if sum(x * y for x, y in zip(a[1], b[1])) < 0)
    speeds = sorted(d / dt for d, dt in steps)
    s = sorted(dts)
    span = samples[-1][0] - samples[0][0]
    print(f"user{user}: {len(samples)} samples over {span:.1f} s ({(len(samples) - 1) / span:.1f} Hz"
          f" mean); dt ms median {1e3 * percentile(s, 50):.1f}, 5-95% {1e3 * percentile(s, 5):.1f}"
          f"-{1e3 * percentile(s, 95):.1f}, max {1e3 * s[-1]:.0f}; gaps > {1e3 * GAP_S:.0f} ms"
          f" {sum(1 for d in dts if d > GAP_S)}; repeated times dropped {dropped}; repeated"
          f" poses {sum(1 for d, _ in steps if d == 0.0)}; q/-q flips {flips}; steps > "
          f"{GLITCH_DEG_S:.0f} deg/s {sum(1 for v in speeds if v > GLITCH_DEG_S)} (fastest "
          f"{speeds[-1]:.0f}, 99.9% {percentile(speeds, 99.9):.0f} deg/s)")


def write_log(path, samples):
    with open(path, "w") as f:
        f.write("time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n")
        t0 = samples[0][0]
        for t, (w, x, y, z) in samples:
            f.write(f"{round((t - t0) * 1e9)},0,0,0,{w:.9f},{x:.9f},{y:.9f},{z:.9f}\n")


def quaternion_product(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def inject_glitch(src, dst, t0_s, span_s=0.3):
    rng = random.Random(7)
    with open(src) as f:
        lines = f.read().splitlines()
    out, turn = [lines[0]], None
    for line in lines[1:]:
        fields = line.split(",")
        if t0_s <= int(fields[0]) / 1e9 < t0_s + span_s:
            if turn is None or rng.random() < 0.5:
                axis = [rng.gauss(0, 1) for _ in range(3)]
                norm = math.sqrt(sum(a * a for a in axis))
                half = math.radians(rng.uniform(43, 126)) / 2
                turn = (math.cos(half),) + tuple(math.sin(half) * a / norm for a in axis)
            q = quaternion_product(turn, tuple(float(v) for v in fields[4:8]))
            fields[4:8] = [f"{v:.9f}" for v in q]
        out.append(",".join(fields))
    with open(dst, "w") as f:
        f.write("\n".join(out) + "\n")


def main(argv):
    if len(argv) == 5 and argv[1] == "--inject-glitch":
        inject_glitch(argv[2], argv[3], float(argv[4]))
        return
    if len(argv) == 3 and argv[1] == "--stats":
        for user in TUNING_USERS + HELDOUT_USERS:
            stats(user, *increasing(parse(read_source(argv[2], user), f"user{user}")))
        return
    if len(argv) != 3:
        sys.exit(__doc__)
    source = None if argv[1] == "--download" else argv[1]
    for part, users in (("tuning", TUNING_USERS), ("heldout", HELDOUT_USERS)):
        os.makedirs(os.path.join(argv[2], part), exist_ok=True)
        for user in users:
            samples, dropped = increasing(parse(read_source(source, user), f"user{user}"))
            path = os.path.join(argv[2], part, f"user{user}.csv")
            write_log(path, samples)
            print(f"{path}: {len(samples)} samples ({dropped} repeated times dropped)")


if __name__ == "__main__":
    main(sys.argv)

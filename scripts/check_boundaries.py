#!/usr/bin/env python3
"""scripts/check_boundaries.py — each part includes only its own headers, core's, and the public
headers of the parts it links in CMake; no part reaches into another's src/ or backend folders;
only app/ wires several sibling parts together (docs/architecture.md, "Boundaries").

usage: scripts/check_boundaries.py [--root DIR] [--graph]
"""
import argparse
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks.cmake_links import links, reachable  # noqa: E402
from checks.source_tree import CXX_SUFFIXES, files, parts, read, split_cxx  # noqa: E402

_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*[<"]([^>"]+)[>"]', re.M)

# The part that wires the others: it may use any part.
WIRING_PART = "app"
# Parts other than app that use more than one sibling, and why that is not wiring: each is a
# backend of those siblings, or the loop that runs between them, not a place that connects them.
# The simulated cell's virtual camera is drawn with renderer's GL helpers
# (renderer/headless_context.h) and stamps capture's frame code (capture/frame_code.h) into each
# frame, as a real camera's frames carry it. The contracts a camera or an audio input implements
# are core's (core/stereo_source.h, core/stream_input.h), so providing one (network's received
# video and sound) needs no sibling. teleop's pose loop reads the head from a tracking::PoseSource
# through tracking's predictor and sends targets to a robotlink::RobotLink (its mapping solves
# robotlink's IRB140 kinematics), and its view solver uploads each camera frame to the display
# target's renderer::FrameDrawer; app opens the source, the link and the target and hands them in.
SEVERAL_SIBLINGS_ALLOWED = {
    "simcell": {"capture", "renderer"},
    "teleop": {"tracking", "robotlink", "renderer"},
}


def includes(text):
    """(line, path) of each #include in `text` that is not inside a comment."""
    _, comments = split_cxx(text)
    for m in _INCLUDE.finditer(text):
        if comments[m.start(1)] == " ":
            yield text.count("\n", 0, m.start()) + 1, m.group(1)


def check(root):
    part_names = parts(root)
    link_table = links(root, part_names)
    allowed = reachable(link_table)
    problems = []
    siblings_used = {p: set() for p in part_names}
    for rel in files(root, CXX_SUFFIXES):
        part = rel.split(os.sep)[0]
        if part not in part_names:
            continue
        for line, path in includes(read(root, rel)):
            segments = path.split("/")
            other = segments[0]
            if other not in part_names or other == part or len(segments) < 2:
                continue
            where = f"{rel}:{line}: #include \"{path}\""
            rest = os.path.join(*segments[1:])
            if os.path.isfile(os.path.join(root, other, "include", other, rest)):
                if other != "core":
                    siblings_used[part].add(other)
                if other not in allowed[part]:
                    problems.append(f"{where}: {part} does not link periscope::{other} in CMake")
            elif os.path.isfile(os.path.join(root, other, rest)):
                problems.append(f"{where}: an internal header of {other} (only {other}'s own "
                                f"targets and periscope::{other}_internals reach it)")
            else:
                problems.append(f"{where}: {other} has no such public header")
    for part, used in siblings_used.items():
        excess = used - SEVERAL_SIBLINGS_ALLOWED.get(part, set())
        if part != WIRING_PART and len(used) > 1 and excess:
            problems.append(f"{part}/ includes the headers of {', '.join(sorted(used))}: only "
                            f"{WIRING_PART}/ wires sibling parts together")
    for part in part_names:
        if part != WIRING_PART and WIRING_PART in allowed[part]:
            problems.append(f"{part}/CMakeLists.txt links {WIRING_PART}: no part depends on it")
    return allowed, problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--graph", action="store_true", help="print the parts each part may include")
    args = ap.parse_args()
    allowed, problems = check(args.root)
    if args.graph:
        for part, others in allowed.items():
            print(f"{part}: {' '.join(sorted(others)) or '-'}")
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} boundary problem(s)")
        return 1
    print("boundaries: every part includes only itself, core and the parts it links")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""scripts/check_layout.py — every header outside tests/ is a part's public header
(<part>/include/<part>/...), one of its shared internals (<part>/src/...) or one of a backend's
(<part>/<backend>/..., a folder of the part holding C++ sources) (docs/architecture.md, "Layout").

usage: scripts/check_layout.py [--root DIR]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks.source_tree import files, parts  # noqa: E402

HEADER_SUFFIXES = (".h", ".hpp", ".hh", ".hxx", ".inl")


def is_backend_folder(root, part, folder):
    path = os.path.join(root, part, folder)
    return any(name.endswith((".cpp", ".cc")) for name in os.listdir(path))


def misplaced(root, rel, part_names):
    """Why the header at `rel` breaks the layout, or None where it is in place."""
    segments = rel.split(os.sep)
    part = segments[0]
    if part not in part_names:
        return f"'{part}/' is not a part (parts: {', '.join(part_names)})"
    if len(segments) == 2:
        return (f"at the root of {part}/: move it to {part}/include/{part}/, {part}/src/ or a "
                f"backend folder")
    if segments[1] == "include":
        if len(segments) < 4 or segments[2] != part:
            return f"a public header belongs under {part}/include/{part}/"
        return None
    if segments[1] == "src":
        return None
    if not is_backend_folder(root, part, segments[1]):
        return (f"{part}/{segments[1]}/ holds no C++ source, so it is no backend folder: move the "
                f"header to {part}/src/ or beside the backend that uses it")
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    args = ap.parse_args()
    part_names = parts(args.root)
    headers = files(args.root, HEADER_SUFFIXES, skip_top=("tests",))
    problems = [(rel, why) for rel in headers
                if (why := misplaced(args.root, rel, part_names)) is not None]
    for rel, why in problems:
        print(f"{rel}: {why}")
    if problems:
        print(f"{len(problems)} header(s) out of the layout")
        return 1
    print(f"layout: {len(headers)} headers, each public, in src/ or in a backend folder")
    return 0


if __name__ == "__main__":
    sys.exit(main())

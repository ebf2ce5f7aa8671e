#!/usr/bin/env python3
"""scripts/check_function_length.py — no function outside tests/ is longer than 120 lines, save
those in scripts/long_functions.txt, which may not grow (docs/architecture.md, "Checks").

A function's length is its body's: from the line of `{` to the line of `}`, both counted.

usage: scripts/check_function_length.py [--root DIR] [--allow FILE] [--max LINES]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks.functions import functions  # noqa: E402
from checks.source_tree import CXX_SUFFIXES, files, read  # noqa: E402


def read_allow_list(path):
    """(allowed, limits): {(file, function): lines} for today's long functions, and
    {(file, function): lines} for functions held below the default limit."""
    allowed, limits = {}, {}
    with open(path, encoding="utf-8") as f:
        for number, raw in enumerate(f, 1):
            line = raw.split("#", 1)[0].split()
            if not line:
                continue
            table = allowed
            if line[0] == "limit":
                table, line = limits, line[1:]
            if len(line) != 3 or not line[2].isdigit():
                raise SystemExit(f"{path}:{number}: expected '[limit] FILE FUNCTION LINES', "
                                 f"got {raw.strip()!r}")
            table[(line[0], line[1])] = int(line[2])
    return allowed, limits


def display_path(path, root):
    """`path` relative to `root` when it lies inside it, else as given."""
    rel = os.path.relpath(os.path.abspath(path), os.path.abspath(root))
    return path if rel.startswith("..") else rel


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(here))
    ap.add_argument("--allow", default=os.path.join(here, "long_functions.txt"))
    ap.add_argument("--max", type=int, default=120)
    args = ap.parse_args()
    allowed, limits = read_allow_list(args.allow)
    allow_name = display_path(args.allow, args.root)

    problems, seen = [], set()
    for rel in files(args.root, CXX_SUFFIXES, skip_top=("tests",)):
        try:
            found = functions(read(args.root, rel))
        except ValueError as e:
            problems.append(f"{rel}: cannot match its braces ({e})")
            continue
        for fn in found:
            key = (rel, fn.name)
            limit = min(args.max, limits.get(key, args.max))
            where = f"{rel}:{fn.first_line}: {fn.name}"
            if key in allowed:
                seen.add(key)
                if fn.lines > allowed[key]:
                    problems.append(f"{where} is {fn.lines} lines, longer than the "
                                    f"{allowed[key]} its allow-list entry permits: split it")
                elif fn.lines <= limit:
                    problems.append(f"{where} is {fn.lines} lines (limit {limit}): delete its "
                                    f"line from {allow_name}")
                elif fn.lines < allowed[key]:
                    print(f"note: {where} is {fn.lines} lines; its allow-list entry "
                          f"says {allowed[key]}")
            elif fn.lines > limit:
                problems.append(f"{where} is {fn.lines} lines, over the limit of {limit}: split it")
    for key in sorted(set(allowed) - seen):
        problems.append(f"{key[0]}: no function {key[1]} any more: delete its line from "
                        f"{allow_name}")
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} function-length problem(s)")
        return 1
    print(f"function length: every function within {args.max} lines, "
          f"{len(allowed)} allowed long")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""scripts/check_comments.py — no comment outside tests/ and docs/ points at an issue or a branch
("issue 12", "(#19)", "robotlink2", "round 3"): comments refer to code and docs, which stay. Those
still waiting for a rewrite are listed in scripts/comment_references.txt
(docs/architecture.md, "Checks").

usage: scripts/check_comments.py [--root DIR] [--allow FILE]
"""
import argparse
import io
import os
import re
import sys
import tokenize

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks.source_tree import files, read, split_cxx  # noqa: E402

REFERENCE = re.compile(
    r"\bissues?[ -]?#?\d+\b"  # issue 12, issue-8, issues 4
    r"|\b(?:the|this|that)\s+issue\b"  # the figure
    r"|(?:^|[\s(\[,])#\d+\b"  # (#19), #19
    r"|\b(?:pull request|PR)\s*#?\d+\b"
    r"|\b(?:issue|robotlink|round|trial|step)\d+\b"  # branch names: issue19, robotlink2
    r"|\bround\s+\d+\b",  # round 3
    re.I)

C_LIKE = (".h", ".hpp", ".cpp", ".cc", ".c", ".frag", ".vert", ".glsl", ".proto")
HASH = (".cmake", ".sh", ".toml", ".txt", ".in", ".supp")
KNOWN = C_LIKE + HASH + (".py", ".mod")
SELF = os.path.join("scripts", "check_comments.py")  # its patterns' examples are no references


def comment_lines(rel, text):
    """(line, comment text) for each line of a comment in `text`."""
    name = os.path.basename(rel)
    if name.endswith(C_LIKE):
        _, comments = split_cxx(text)
        for number, line in enumerate(comments.split("\n"), 1):
            if line.strip():
                yield number, line.strip()
    elif name.endswith(".py"):
        try:
            for tok in tokenize.generate_tokens(io.StringIO(text).readline):
                if tok.type == tokenize.COMMENT:
                    yield tok.start[0], tok.string
        except (tokenize.TokenError, SyntaxError):
            yield from _line_comments(text, "#")
    elif name.endswith(".mod"):  # RAPID
        yield from _line_comments(text, "!")
    elif name == "CMakeLists.txt" or name.endswith(HASH) or _is_shell(text):
        yield from _line_comments(text, "#")


def _is_shell(text):
    return text.startswith("#!") and "sh" in text.split("\n", 1)[0]


def _line_comments(text, mark):
    for number, line in enumerate(text.split("\n"), 1):
        at = line.find(mark)
        if at >= 0 and not line.startswith("#!"):
            yield number, line[at:]


def read_allow_list(path):
    """{(file, reference text lower-cased)}. A line whose first non-blank character is '#' is a
    comment; any other '#' belongs to the entry, as references such as '#19' contain one."""
    entries = set()
    with open(path, encoding="utf-8") as f:
        for number, raw in enumerate(f, 1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            file_, _, ref = line.partition(" ")
            if not ref.strip():
                raise SystemExit(f"{path}:{number}: expected 'FILE REFERENCE', got {raw.strip()!r}")
            entries.add((file_, ref.strip().lower()))
    return entries


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(here))
    ap.add_argument("--allow", default=os.path.join(here, "comment_references.txt"))
    args = ap.parse_args()
    allowed = read_allow_list(args.allow)
    rel_allow = os.path.relpath(os.path.abspath(args.allow), os.path.abspath(args.root))
    allow_name = args.allow if rel_allow.startswith("..") else rel_allow

    problems, seen = [], set()
    for rel in files(args.root, "", skip_top=("tests", "docs")):
        name = os.path.basename(rel)
        # The allow list quotes references by design.
        if rel in (SELF, rel_allow) or ("." in name and not name.endswith(KNOWN)):
            continue
        text = read(args.root, rel)
        for number, comment in comment_lines(rel, text):
            for m in REFERENCE.finditer(comment):
                ref = " ".join(m.group(0).split()).strip("(,[ ").lower()
                if (rel, ref) in allowed:
                    seen.add((rel, ref))
                    continue
                problems.append(f"{rel}:{number}: '{m.group(0).strip()}' in a comment: say which "
                                f"code or doc is meant instead ({comment[:80]})")
    for rel, ref in sorted(allowed - seen):
        problems.append(f"{rel}: no comment says '{ref}' any more: delete its line from "
                        f"{allow_name}")
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} comment reference problem(s)")
        return 1
    print(f"comments: none names an issue or a branch ({len(allowed)} allowed until rewritten)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

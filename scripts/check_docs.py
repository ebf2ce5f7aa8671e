#!/usr/bin/env python3
"""scripts/check_docs.py — every relative link in the Markdown documents (README.md, docs/*.md, a
part's README.md) names a file that exists and, with a #fragment, a heading that file has; and
docs/README.md, the docs index, lists every document in docs/ (docs/architecture.md, "Checks").

usage: scripts/check_docs.py [--root DIR]
"""
import argparse
import os
import re
import sys
import unicodedata

_LINK = re.compile(r"(?<!!)\[[^\]\n]*\]\(([^)\s]+)\)|!\[[^\]\n]*\]\(([^)\s]+)\)")
_HEADING = re.compile(r"^(#{1,6})[ \t]+(.*?)[ \t#]*$")
_FENCE = re.compile(r"^[ \t]*(```|~~~)")
_EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.I)  # https:, mailto:, ...
INDEX = os.path.join("docs", "README.md")


def documents(root):
    """Repository-relative paths of the documents checked: README.md, every docs/*.md and the
    README.md of each top-level folder."""
    found = []
    if os.path.isfile(os.path.join(root, "README.md")):
        found.append("README.md")
    docs = os.path.join(root, "docs")
    if os.path.isdir(docs):
        found += [os.path.join("docs", n) for n in sorted(os.listdir(docs)) if n.endswith(".md")]
    for top in sorted(os.listdir(root)):
        if top.startswith(".") or top in ("docs", "build") or top.startswith("build"):
            continue
        if os.path.isfile(os.path.join(root, top, "README.md")):
            found.append(os.path.join(top, "README.md"))
    return found


def prose_lines(text):
    """(line number, line) outside fenced code blocks, with inline code spans blanked."""
    in_fence = False
    for number, line in enumerate(text.split("\n"), 1):
        if _FENCE.match(line):
            in_fence = not in_fence
            continue
        if not in_fence:
            yield number, re.sub(r"`[^`]*`", lambda m: " " * len(m.group(0)), line)


def slug(heading):
    """GitHub's anchor for a heading: lower case, markup and punctuation dropped (letters,
    digits, '-', '_' and spaces kept), spaces to '-'."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link keeps its text
    text = text.replace("`", "").strip().lower()
    kept = "".join(c for c in text
                   if c in "-_ " or unicodedata.category(c)[0] in "LN")
    return kept.replace(" ", "-")


def anchors(text):
    """Every heading's anchor in a document; a repeated one gets -1, -2, ... as on GitHub."""
    seen = {}
    out = set()
    in_fence = False
    for line in text.split("\n"):
        if _FENCE.match(line):
            in_fence = not in_fence
            continue
        m = None if in_fence else _HEADING.match(line)
        if not m:
            continue
        base = slug(m.group(2))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def read(root, rel):
    with open(os.path.join(root, rel), encoding="utf-8") as f:
        return f.read()


def check_links(root, rel, text, anchor_cache):
    problems = []
    here = os.path.dirname(rel)
    for number, line in prose_lines(text):
        for m in _LINK.finditer(line):
            target = m.group(1) or m.group(2)
            if _EXTERNAL.match(target):
                continue
            path, _, fragment = target.partition("#")
            dest = os.path.normpath(os.path.join(here, path)) if path else rel
            where = f"{rel}:{number}: ({target})"
            if not os.path.exists(os.path.join(root, dest)):
                problems.append(f"{where}: no file {dest}")
                continue
            if not fragment:
                continue
            if not dest.endswith(".md"):
                problems.append(f"{where}: a #fragment on {dest}, which is not a document")
                continue
            if dest not in anchor_cache:
                anchor_cache[dest] = anchors(read(root, dest))
            if fragment not in anchor_cache[dest]:
                problems.append(f"{where}: {dest} has no heading with the anchor #{fragment}")
    return problems


def check_index(root, docs):
    """docs/README.md links every document in docs/."""
    in_docs = [d for d in docs if os.path.dirname(d) == "docs" and d != INDEX]
    if not in_docs:
        return []
    if INDEX not in docs:
        return [f"{INDEX}: missing: the docs index must list every document in docs/"]
    linked = set()
    for _, line in prose_lines(read(root, INDEX)):
        for m in _LINK.finditer(line):
            target = (m.group(1) or m.group(2)).partition("#")[0]
            if target and not _EXTERNAL.match(target):
                linked.add(os.path.normpath(os.path.join("docs", target)))
    return [f"{INDEX}: does not list {d}" for d in in_docs if d not in linked]


def check(root):
    docs = documents(root)
    cache = {}
    problems = []
    for rel in docs:
        problems += check_links(root, rel, read(root, rel), cache)
    return docs, problems + check_index(root, docs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    args = ap.parse_args()
    docs, problems = check(args.root)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} documentation link problem(s)")
        return 1
    print(f"docs: every relative link in {len(docs)} documents resolves; the index lists them all")
    return 0


if __name__ == "__main__":
    sys.exit(main())

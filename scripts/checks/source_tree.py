"""scripts/checks/source_tree.py — the repository as the tree checks see it: its parts, its files
and C++ source with comments and literals blanked (docs/architecture.md, "Checks")."""
import os
import re

CXX_SUFFIXES = (".h", ".hpp", ".cpp", ".cc")


def parts(root):
    """The parts, in the order the root CMakeLists.txt adds them (its `foreach(part ...)`)."""
    with open(os.path.join(root, "CMakeLists.txt"), encoding="utf-8") as f:
        m = re.search(r"foreach\(part\s+([^)]*)\)", f.read())
    if not m:
        raise SystemExit(f"{root}/CMakeLists.txt: no `foreach(part ...)` listing the parts")
    return [p for p in m.group(1).split() if os.path.isdir(os.path.join(root, p))]


def is_build_dir(path):
    return os.path.exists(os.path.join(path, "CMakeCache.txt"))


def files(root, suffixes, skip_top=()):
    """Repository-relative paths of files ending in one of `suffixes`, sorted; hidden folders,
    build folders (they hold a CMakeCache.txt) and the top-level folders in `skip_top` are left
    out."""
    found = []
    for dirpath, dirnames, filenames in os.walk(root):
        rel_dir = os.path.relpath(dirpath, root)
        keep = []
        for d in dirnames:
            full = os.path.join(dirpath, d)
            if d.startswith(".") or is_build_dir(full) or os.path.islink(full):
                continue
            if rel_dir == "." and (d in skip_top or d.startswith("build")):
                continue
            keep.append(d)
        dirnames[:] = keep
        for name in filenames:
            if name.endswith(suffixes):
                found.append(os.path.normpath(os.path.join(rel_dir, name)))
    return sorted(found)


def read(root, rel):
    with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
        return f.read()


_RAW_PREFIX = re.compile(r'(?:u8|u|U|L)?R"([^()\\\s]{0,16})\(')


def split_cxx(text):
    """(code, comments): two strings as long as `text`, with the same line breaks. `code` has
    comments, string and character literals (raw strings included) and preprocessor lines blanked
    to spaces; `comments` keeps only the comments' text. Digit separators (1'000) stay code."""
    code = list(text)
    comments = [c if c == "\n" else " " for c in text]
    n = len(text)

    def blank(a, b):
        for k in range(a, b):
            if code[k] != "\n":
                code[k] = " "

    i = 0
    at_line_start = True
    while i < n:
        c = text[i]
        if c == "\n":
            at_line_start = True
            i += 1
            continue
        if at_line_start and c == "#":
            # A preprocessor line, with its continuations; a comment on it is still a comment.
            j = i
            while j < n and text[j] != "\n":
                if text.startswith("//", j) or text.startswith("/*", j):
                    break
                if text[j] == "\\" and j + 1 < n and text[j + 1] == "\n":
                    j += 2
                    continue
                j += 1
            blank(i, j)
            i = j
            at_line_start = False
            continue
        if not c.isspace():
            at_line_start = False
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            comments[i:j] = text[i:j]
            blank(i, j)
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            for k in range(i, j):
                comments[k] = text[k]
            blank(i, j)
            i = j
        elif c == '"' or (c in "uUL" and _RAW_PREFIX.match(text, i) and not _ident_before(text, i)):
            m = _RAW_PREFIX.match(text, i)
            if m:
                end = text.find(")" + m.group(1) + '"', m.end())
                j = n if end < 0 else end + len(m.group(1)) + 2
            else:
                j = _literal_end(text, i, '"')
            blank(i, j)
            i = j
        elif c == "R" and text.startswith('R"', i) and not _ident_before(text, i):
            m = _RAW_PREFIX.match(text, i)
            if m:
                end = text.find(")" + m.group(1) + '"', m.end())
                j = n if end < 0 else end + len(m.group(1)) + 2
            else:
                j = _literal_end(text, i + 1, '"')
            blank(i, j)
            i = j
        elif c == "'":
            if _digit_separator(text, i):
                i += 1
                continue
            j = _literal_end(text, i, "'")
            blank(i, j)
            i = j
        else:
            i += 1
    return "".join(code), "".join(comments)


def _ident_before(text, i):
    return i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")


def _digit_separator(text, i):
    """A ' inside a number (1'000'000, 0xFF'FF) rather than the start of a character literal."""
    j = i
    while j > 0 and (text[j - 1].isalnum() or text[j - 1] in "_'."):
        j -= 1
    return j < i and text[j].isdigit() and i + 1 < len(text) and text[i + 1].isalnum()


def _literal_end(text, i, quote):
    """Index just past the literal opening at text[i] (a quote, or a prefix before one)."""
    j = text.index(quote, i) + 1
    n = len(text)
    while j < n and text[j] != quote and text[j] != "\n":
        j += 2 if text[j] == "\\" else 1
    return min(j + 1, n)


def line_of(text, index):
    return text.count("\n", 0, index) + 1

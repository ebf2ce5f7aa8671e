"""scripts/checks/cmake_links.py — which parts each part links, read from the
target_link_libraries() calls in its CMakeLists.txt files."""
import os
import re

_CALL = re.compile(r"\btarget_link_libraries\s*\(([^)]*)\)", re.S)
_KEYWORDS = {"PUBLIC", "PRIVATE", "INTERFACE"}


def _part_of(token, part_names):
    """The part a CMake target name belongs to (periscope::capture, periscope_capture_base,
    periscope::robotlink_internals, periscope_app_lib), or None."""
    m = re.fullmatch(r"periscope(?:::|_)(\w+)", token)
    if not m:
        return None
    name = m.group(1)
    for part in sorted(part_names, key=len, reverse=True):
        if name == part or name.startswith(part + "_"):
            return part
    return None


def links(root, part_names):
    """{part: (public, private)}: the other parts each part's targets link, split by how they
    are linked (a plain signature counts as public)."""
    result = {p: (set(), set()) for p in part_names}
    for part in part_names:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, part)):
            dirnames[:] = [d for d in dirnames if not d.startswith(".")]
            if "CMakeLists.txt" not in filenames:
                continue
            with open(os.path.join(dirpath, "CMakeLists.txt"), encoding="utf-8") as f:
                text = re.sub(r"#[^\n]*", "", f.read())
            for call in _CALL.finditer(text):
                tokens = call.group(1).split()
                public, private = result[part]
                into = public
                for token in tokens[1:]:
                    if token in _KEYWORDS:
                        into = private if token == "PRIVATE" else public
                        continue
                    other = _part_of(token, part_names)
                    if other is not None and other != part:
                        into.add(other)
    return result


def reachable(link_table):
    """{part: parts whose public headers it may include}: the parts it links, and what they
    link publicly, transitively (CMake passes PUBLIC include paths on)."""
    def public_closure(part, seen):
        for other in link_table[part][0]:
            if other not in seen:
                seen.add(other)
                public_closure(other, seen)
        return seen

    out = {}
    for part, (public, private) in link_table.items():
        seen = set()
        for other in public | private:
            seen.add(other)
            public_closure(other, seen)
        seen.discard(part)
        out[part] = seen
    return out

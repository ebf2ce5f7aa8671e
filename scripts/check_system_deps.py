#!/usr/bin/env python3
"""scripts/check_system_deps.py — every system header the build compiled against and every shared
library its programs load belongs to a Debian package that scripts/install-deps.sh installs: one of
its list, or in the Depends/Pre-Depends closure of that list and of a minbase root (Essential
packages and apt). Recommends do not count: install-deps.sh installs with --no-install-recommends,
and a package that came along as a Recommends on the developer's machine is missing on a fresh one.

Headers come from ninja's dependency log (`ninja -t deps`), libraries from `ldd` on every ELF
program and library in the build folder; each is mapped to its package with one batched `dpkg -S`,
and the closure comes from one `apt-cache depends --recurse` call. Modules loaded at run time
(GStreamer plug-ins, Mesa's drivers) are not seen here: scripts/fresh-machine-check.sh covers them.

usage: scripts/check_system_deps.py --build DIR [--root DIR] [--drop PKG ...]
  --drop PKG  judge as if PKG were not installed (the will-fail sample: the check must then name
              every file of PKG the build uses)
exit: 0 all covered, 1 files outside the closure (each named with its package and the source file
      or program that needed it), 2 the check could not run (no ninja log, no dpkg/apt-cache),
      77 not a Ninja build (the check reads ninja's log)
"""
import argparse
import os
import re
import subprocess
import sys

SKIP = 77
ARCH_SUFFIX = re.compile(r":(any|native|amd64|arm64|i386|armhf|all)$")


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def listed_packages(install_deps):
    """The packages=( ... ) array of install-deps.sh, comments dropped."""
    with open(install_deps, encoding="utf-8") as f:
        text = f.read()
    m = re.search(r"^packages=\((.*?)^\)", text, re.S | re.M)
    if not m:
        sys.exit(f"check_system_deps: no packages=( ... ) list in {install_deps}")
    words = []
    for line in m.group(1).splitlines():
        words += line.split("#", 1)[0].split()
    return words


def essential_packages():
    """What a minbase root holds before install-deps runs: Essential packages and apt."""
    out = run(["dpkg-query", "-W", "-f", "${Package}\t${Essential}\n"]).stdout
    return sorted({line.split("\t")[0] for line in out.splitlines()
                   if line.endswith("\tyes")} | {"apt"})


def parse_depends(text):
    """apt-cache depends output -> {package: [[alternative, ...], ...]}; a virtual package's
    alternatives are its providers."""
    graph, pkg, groups, pending_or = {}, None, None, False
    for line in text.splitlines():
        if not line.strip():
            continue
        if not line[0].isspace():
            pkg = ARCH_SUFFIX.sub("", line.strip().strip("<>"))
            groups = graph.setdefault(pkg, [])
            pending_or = False
            continue
        stripped = line.strip()
        m = re.match(r"(\|?)(Depends|PreDepends):\s*(\S+)", stripped)
        if m:
            name = m.group(3)
            inner = ARCH_SUFFIX.sub("", name.strip("<>"))
            name = f"<{inner}>" if name.startswith("<") else inner
            if pending_or and groups:
                groups[-1].append(name)
            else:
                groups.append([name])
            pending_or = m.group(1) == "|"
        elif line.startswith("    ") and groups is not None and groups:
            groups[-1].append(ARCH_SUFFIX.sub("", stripped))  # a provider of <virtual>
    return graph


def closure(roots, graph):
    """Packages apt installs for `roots`: every root is asked for first, then for each dependency
    an alternative already chosen wins, else the first real package of the group (a virtual name
    stands for its providers, which follow it in the group)."""
    chosen, todo = set(roots), list(roots)
    while todo:
        for group in graph.get(todo.pop(0), []):
            real = [a for a in group if not a.startswith("<")]
            if any(a.strip("<>") in chosen for a in group) or not real:
                continue
            chosen.add(real[0])
            todo.append(real[0])
    return chosen


def system_headers(build, root):
    """{absolute header path: first source file that pulled it in} from ninja's deps log."""
    proc = run(["ninja", "-C", build, "-t", "deps"])
    if proc.returncode != 0:
        sys.exit(f"check_system_deps: `ninja -C {build} -t deps` failed: {proc.stderr.strip()}")
    headers, source = {}, None
    inside = (os.path.realpath(root) + os.sep, os.path.realpath(build) + os.sep)
    for line in proc.stdout.splitlines():
        if not line.startswith(" "):
            source = None
            continue
        path = line.strip()
        if not os.path.isabs(path):
            path = os.path.join(build, path)
        if source is None:
            source = os.path.relpath(path, root)  # the first dependency is the compiled file
            continue
        if os.path.realpath(path).startswith(inside):
            continue
        headers.setdefault(os.path.normpath(path), source)
    return headers


def elf_files(build):
    for dirpath, dirnames, filenames in os.walk(build):
        dirnames[:] = [d for d in dirnames if d != "CMakeFiles"]
        for name in filenames:
            path = os.path.join(dirpath, name)
            if os.path.islink(path) or not os.path.isfile(path):
                continue
            if not (os.access(path, os.X_OK) or ".so" in name):
                continue
            with open(path, "rb") as f:
                if f.read(4) == b"\x7fELF":
                    yield path


def system_libraries(build):
    """({library path: first program that loads it}, [(program, library) ldd could not find])."""
    libs, unresolved, programs = {}, [], sorted(elf_files(build))
    for i in range(0, len(programs), 64):
        out = run(["ldd", *programs[i:i + 64]]).stdout
        program = programs[i] if len(programs[i:i + 64]) == 1 else None
        for line in out.splitlines():
            if not line.startswith(("\t", " ")):
                program = line.rstrip(":")
                continue
            m = re.match(r"\s*(\S+) => (\S+)", line)
            if m and m.group(2) == "not":
                unresolved.append((os.path.relpath(program, build), m.group(1)))
            elif m and not os.path.realpath(m.group(2)).startswith(os.path.realpath(build)):
                libs.setdefault(m.group(2), os.path.relpath(program, build))
    return libs, unresolved


def path_variants(path):
    """dpkg records the path the package shipped: /lib or /usr/lib, the link or its target."""
    out = []
    for p in (path, os.path.realpath(path)):
        out.append(p)
        for a, b in (("/usr/lib/", "/lib/"), ("/usr/bin/", "/bin/"), ("/usr/sbin/", "/sbin/")):
            if p.startswith(a):
                out.append(b + p[len(a):])
            elif p.startswith(b):
                out.append(a + p[len(b):])
    return list(dict.fromkeys(out))


def owners(paths):
    """{path: package} via one dpkg -S over every variant of every path."""
    variants = {p: path_variants(p) for p in paths}
    queried = sorted({v for vs in variants.values() for v in vs})
    owner_of = {}
    for i in range(0, len(queried), 2000):
        out = run(["dpkg", "-S", *queried[i:i + 2000]]).stdout
        for line in out.splitlines():
            if line.startswith("diversion ") or ": " not in line:
                continue
            pkgs, path = line.split(": ", 1)
            owner_of.setdefault(path, ARCH_SUFFIX.sub("", pkgs.split(", ")[0]))
    return {p: next((owner_of[v] for v in vs if v in owner_of), None) for p, vs in variants.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--build", required=True)
    ap.add_argument("--drop", action="append", default=[])
    args = ap.parse_args()
    if not os.path.exists(os.path.join(args.build, "build.ninja")):
        print(f"check_system_deps: {args.build} is not a Ninja build (configure with -G Ninja); "
              "the check reads ninja's dependency log")
        return SKIP
    for tool in ("dpkg", "apt-cache", "ldd", "ninja"):
        if run(["sh", "-c", f"command -v {tool}"]).returncode != 0:
            print(f"check_system_deps: needs `{tool}` (a Debian system)")
            return 2

    listed = listed_packages(os.path.join(args.root, "scripts", "install-deps.sh"))
    roots = [p for p in listed + essential_packages() if p not in args.drop]
    depends = run(["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests",
                   "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances", *roots])
    if depends.returncode != 0:
        print(f"check_system_deps: apt-cache depends failed: {depends.stderr.strip()}")
        return 2
    have = closure(roots, parse_depends(depends.stdout)) - set(args.drop)

    headers = system_headers(args.build, args.root)
    libs, unresolved = system_libraries(args.build)
    owner = owners(list(headers) + list(libs))
    problems = []
    for kind, needed in (("header", headers), ("library", libs)):
        for path, user in sorted(needed.items()):
            pkg = owner[path]
            if pkg is None:
                problems.append(f"{kind} {path}: no Debian package owns it (needed by {user})")
            elif pkg not in have:
                problems.append(f"{kind} {path}: package {pkg} is outside install-deps.sh's "
                                f"closure (needed by {user}): add {pkg} to scripts/install-deps.sh")
    problems += [f"library {lib}: not found by ldd (needed by {prog})" for prog, lib in unresolved]
    for line in problems:
        print(line)
    dropped = f", as if {', '.join(args.drop)} were not installed" if args.drop else ""
    if problems:
        print(f"check_system_deps: {len(problems)} file(s) outside the {len(have)} packages "
              f"install-deps.sh brings{dropped}")
        return 1
    print(f"check_system_deps: {len(headers)} system headers and {len(libs)} libraries, each from "
          f"one of the {len(have)} packages install-deps.sh brings ({len(listed)} listed){dropped}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

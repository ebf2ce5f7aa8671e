#!/usr/bin/env python3
"""scripts/test_checks.py — the tree checks (check_layout, check_boundaries,
check_function_length, check_comments, check_docs; check_system_deps's closure logic) fail on small trees that break their rule, and pass on
one that keeps it (the test suite runs them on the real tree as check_* tests).

usage: scripts/test_checks.py [-v]
"""
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from checks.functions import functions  # noqa: E402
from checks.source_tree import split_cxx  # noqa: E402

ROOT_CMAKE = "foreach(part core capture app)\n  add_subdirectory(${part})\nendforeach()\n"
CLEAN = {
    "CMakeLists.txt": ROOT_CMAKE,
    "core/CMakeLists.txt": "add_library(periscope_core STATIC src/clock.cpp)\n",
    "core/include/core/clock.h": "// clock\n#pragma once\n",
    "core/src/clock.cpp": '#include "core/clock.h"\n',
    "capture/CMakeLists.txt": ("add_library(periscope_capture STATIC uvc/uvc.cpp)\n"
                               "target_link_libraries(periscope_capture PUBLIC periscope::core)\n"),
    "capture/include/capture/source.h": '#include "core/clock.h"\n',
    "capture/src/threaded.h": "#pragma once\n",
    "capture/uvc/uvc.h": "#pragma once\n",
    "capture/uvc/uvc.cpp": '#include "capture/uvc/uvc.h"\n#include "capture/src/threaded.h"\n',
    "app/CMakeLists.txt": ("add_library(periscope_app_lib STATIC src/run.cpp)\n"
                           "target_link_libraries(periscope_app_lib PUBLIC periscope::capture)\n"),
    "app/src/run.h": "#pragma once\n",
    "app/src/run.cpp": '#include "app/src/run.h"\n#include "capture/source.h"\n',
}


def body(lines):
    return "void f() {\n" + "  x();\n" * (lines - 2) + "}\n"


class Tree:
    def __init__(self, extra=None, remove=()):
        self.dir = tempfile.TemporaryDirectory(prefix="periscope-checks-")
        unittest.addModuleCleanup(self.dir.cleanup)
        self.root = self.dir.name
        content = dict(CLEAN)
        content.update(extra or {})
        for rel in remove:
            del content[rel]
        for rel, text in content.items():
            path = os.path.join(self.root, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)

    def run(self, script, *args):
        proc = subprocess.run([sys.executable, os.path.join(HERE, script), "--root", self.root,
                               *args], capture_output=True, text=True)
        return proc.returncode, proc.stdout + proc.stderr

    def write(self, rel, text):
        path = os.path.join(self.root, rel)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return path


class LayoutTest(unittest.TestCase):
    def test_clean_tree_passes(self):
        self.assertEqual(Tree().run("check_layout.py")[0], 0)

    def test_misplaced_headers_fail(self):
        cases = {
            "capture/stray.h": "at the root of capture/",
            "capture/include/other.h": "belongs under capture/include/capture/",
            "capture/notes/plan.h": "no backend folder",
            "bench/bench_support.h": "'bench/' is not a part",
        }
        for rel, why in cases.items():
            with self.subTest(rel=rel):
                rc, out = Tree({rel: "#pragma once\n"}).run("check_layout.py")
                self.assertEqual(rc, 1, out)
                self.assertIn(rel, out)
                self.assertIn(why, out)

    def test_tests_folder_is_free(self):
        self.assertEqual(Tree({"tests/support.h": ""}).run("check_layout.py")[0], 0)


class BoundariesTest(unittest.TestCase):
    def test_clean_tree_passes(self):
        rc, out = Tree().run("check_boundaries.py")
        self.assertEqual(rc, 0, out)

    def test_graph_follows_cmake_links(self):
        rc, out = Tree().run("check_boundaries.py", "--graph")
        self.assertIn("app: capture core", out)
        self.assertIn("core: -", out)

    def test_sibling_internal_header_fails(self):
        rc, out = Tree({"app/src/run.cpp": '#include "capture/src/threaded.h"\n'}).run(
            "check_boundaries.py")
        self.assertEqual(rc, 1, out)
        self.assertIn("an internal header of capture", out)

    def test_backend_header_of_sibling_fails(self):
        rc, out = Tree({"app/src/run.cpp": '#include "capture/uvc/uvc.h"\n'}).run(
            "check_boundaries.py")
        self.assertEqual(rc, 1, out)
        self.assertIn("an internal header of capture", out)

    def test_unlinked_part_fails(self):
        rc, out = Tree({"core/src/clock.cpp": '#include "capture/source.h"\n'}).run(
            "check_boundaries.py")
        self.assertEqual(rc, 1, out)
        self.assertIn("core does not link periscope::capture", out)

    def test_commented_include_is_ignored(self):
        text = '/*\n#include "capture/src/threaded.h"\n*/\n// #include "capture/uvc/uvc.h"\n'
        rc, out = Tree({"app/src/run.cpp": text}).run("check_boundaries.py")
        self.assertEqual(rc, 0, out)

    def test_missing_public_header_fails(self):
        rc, out = Tree({"app/src/run.cpp": '#include "capture/nothing.h"\n'}).run(
            "check_boundaries.py")
        self.assertEqual(rc, 1, out)
        self.assertIn("capture has no such public header", out)

    def test_only_app_wires_siblings(self):
        extra = {
            "CMakeLists.txt": "foreach(part core capture audio net app)\nendforeach()\n",
            "audio/CMakeLists.txt": ("target_link_libraries(periscope_audio PUBLIC "
                                     "periscope::core)\n"),
            "audio/include/audio/chain.h": "#pragma once\n",
            "net/CMakeLists.txt": ("target_link_libraries(periscope_net PUBLIC periscope::capture"
                                   "\n  PRIVATE periscope::audio)\n"),
            "net/src/send.cpp": '#include "capture/source.h"\n#include "audio/chain.h"\n',
        }
        rc, out = Tree(extra).run("check_boundaries.py")
        self.assertEqual(rc, 1, out)
        self.assertIn("only app/ wires sibling parts together", out)


class FunctionLengthTest(unittest.TestCase):
    def setUp(self):
        self.tree = Tree({"core/src/long.cpp": "// long\n" + body(130)})
        self.allow = self.tree.write("allow.txt", "# none\n")

    def run_check(self, allow_text=None):
        if allow_text is not None:
            self.tree.write("allow.txt", allow_text)
        return self.tree.run("check_function_length.py", "--allow", self.allow)

    def test_new_long_function_fails(self):
        rc, out = self.run_check()
        self.assertEqual(rc, 1, out)
        self.assertIn("core/src/long.cpp:2: f is 130 lines, over the limit of 120", out)

    def test_allowed_at_its_length_passes(self):
        rc, out = self.run_check("core/src/long.cpp f 130\n")
        self.assertEqual(rc, 0, out)

    def test_grown_function_fails(self):
        rc, out = self.run_check("core/src/long.cpp f 125\n")
        self.assertEqual(rc, 1, out)
        self.assertIn("longer than the 125", out)

    def test_split_function_asks_for_its_entry_to_go(self):
        self.tree.write("core/src/long.cpp", body(60))
        rc, out = self.run_check("core/src/long.cpp f 130\n")
        self.assertEqual(rc, 1, out)
        self.assertIn("delete its line", out)

    def test_vanished_function_asks_for_its_entry_to_go(self):
        rc, out = self.run_check("core/src/long.cpp f 130\ncore/src/long.cpp gone 200\n")
        self.assertEqual(rc, 1, out)
        self.assertIn("no function gone any more", out)

    def test_lower_limit_holds(self):
        self.tree.write("core/src/long.cpp", body(101))
        rc, out = self.run_check("limit core/src/long.cpp f 100\n")
        self.assertEqual(rc, 1, out)
        self.assertIn("over the limit of 100", out)

    def test_tests_folder_is_free(self):
        self.tree.write("core/src/long.cpp", body(10))
        os.makedirs(os.path.join(self.tree.root, "tests"))
        self.tree.write("tests/test_long.cpp", body(300))
        self.assertEqual(self.run_check()[0], 0)

    def test_malformed_allow_list_is_named(self):
        rc, out = self.run_check("core/src/long.cpp f many\n")
        self.assertNotEqual(rc, 0)
        self.assertIn("allow.txt:1", out)


class FunctionFinderTest(unittest.TestCase):
    def test_lengths_and_names(self):
        text = textwrap.dedent("""\
            // a { brace in a comment
            #define OPEN {
            namespace a {
            const int kTable[] = {1, 2, {3}};
            struct S {
              S() : a_{1}, b_(2) {
                int x = 1'000;
              }
              int f() const noexcept { return '{'; }
              bool operator<(const S& o) const { return a_ < o.a_; }
              int a_, b_;
            };
            auto lambda = [](int x) {
              return x;
            };
            template <typename T, int N = 3>
            T g(T t) {
              if (t) {
                const char* s = R"x( } " )x";
              }
              return t;
            }
            auto Foo::Bar::run() -> core::Result<int> {
              for (;;) {
              }
            }
            }  // namespace a
            """)
        found = [(f.name, f.first_line, f.lines) for f in functions(text)]
        self.assertEqual(found, [("S", 6, 3), ("f", 9, 1), ("operator<", 10, 1),
                                 ("lambda", 13, 3), ("g", 17, 6), ("Foo::Bar::run", 23, 4)])

    def test_unbalanced_braces_are_reported(self):
        with self.assertRaises(ValueError):
            functions("void f() {\n")

    def test_split_keeps_comments_apart(self):
        code, comments = split_cxx('int a = 1; // x "y"\nconst char* s = "// no";\n')
        self.assertNotIn("x", code)
        self.assertIn('x "y"', comments)
        self.assertNotIn("no", comments)


class CommentsTest(unittest.TestCase):
    def setUp(self):
        self.tree = Tree()
        self.allow = self.tree.write("allow.txt", "# none\n")

    def run_check(self, allow_text=None):
        if allow_text is not None:
            self.tree.write("allow.txt", allow_text)
        return self.tree.run("check_comments.py", "--allow", self.allow)

    def test_clean_tree_passes(self):
        rc, out = self.run_check()
        self.assertEqual(rc, 0, out)

    def test_references_fail(self):
        cases = {
            "core/src/clock.cpp": "// the fix from issue 12 holds\n",
            "core/include/core/clock.h": "/* see (#19)\n */\n",
            "capture/uvc/uvc.cpp": "int x;  // as on robotlink2\n",
            "capture/CMakeLists.txt": "# round 3 left this\n",
            "app/src/tool.py": "x = 1  # the issue's figure\n",
        }
        for rel, text in cases.items():
            with self.subTest(rel=rel):
                self.setUp()
                self.tree.write(rel, text)
                rc, out = self.run_check()
                self.assertEqual(rc, 1, out)
                self.assertIn(rel, out)

    def test_strings_and_docs_are_free(self):
        self.tree.write("core/src/clock.cpp", 'const char* s = "issue 12";  // a clock\n')
        os.makedirs(os.path.join(self.tree.root, "docs"))
        self.tree.write("docs/history.md", "issue 12\n")
        self.assertEqual(self.run_check()[0], 0)

    def test_allow_list_and_its_staleness(self):
        self.tree.write("core/src/clock.cpp", "// from issue 12\n")
        self.assertEqual(self.run_check("core/src/clock.cpp issue 12\n")[0], 0)
        self.tree.write("core/src/clock.cpp", "// a clock\n")
        rc, out = self.run_check("core/src/clock.cpp issue 12\n")
        self.assertEqual(rc, 1, out)
        self.assertIn("delete its line", out)

    def test_allow_list_entries_may_contain_a_hash(self):
        self.tree.write("core/src/clock.cpp", "// see (#19)\n")
        allow = "# a comment line\n  # an indented one\ncore/src/clock.cpp #19\n"
        rc, out = self.run_check(allow)
        self.assertEqual(rc, 0, out)
        self.tree.write("core/src/clock.cpp", "// a clock\n")
        rc, out = self.run_check(allow)
        self.assertEqual(rc, 1, out)
        self.assertIn("no comment says '#19' any more", out)


class SystemDepsTest(unittest.TestCase):
    """The closure logic of check_system_deps on apt-cache output it did not make itself."""
    APT = textwrap.dedent("""\
        libglfw3-dev
         |Depends: libgl1-mesa-dev
          Depends: libgl-dev
         |Depends: libglfw3
          Depends: libglfw3-wayland
          Depends: <perl:any>
            perl
        libgl1-mesa-dev
          Depends: libglvnd-dev
        libgl-dev
          Depends: libgl1
        libglfw3
          PreDepends: libc6:amd64
        libglfw3-wayland
          Depends: libwayland-client0
        perl
        libc6
        """)

    def closure(self, roots):
        import check_system_deps as deps
        return deps.closure(roots, deps.parse_depends(self.APT))

    def test_first_alternative_and_virtual_providers(self):
        got = self.closure(["libglfw3-dev"])
        self.assertIn("libgl1-mesa-dev", got)  # the first of "A | B"
        self.assertNotIn("libgl-dev", got)  # its alternative, not installed
        self.assertIn("libglfw3", got)
        self.assertNotIn("libglfw3-wayland", got)
        self.assertIn("perl", got)  # <perl:any> stands for its provider
        self.assertIn("libc6", got)  # PreDepends, architecture suffix dropped
        self.assertNotIn("<perl>", got)

    def test_an_alternative_already_chosen_wins(self):
        got = self.closure(["libglfw3-wayland", "libglfw3-dev"])
        self.assertIn("libglfw3-wayland", got)
        self.assertNotIn("libglfw3", got)

    def test_install_deps_list_is_read_without_comments(self):
        import check_system_deps as deps
        tree = Tree({"scripts/install-deps.sh": "packages=(\n  # a comment libnot\n  liba libb  # c\n"
                     "  libc\n)\n"})
        got = deps.listed_packages(os.path.join(tree.root, "scripts/install-deps.sh"))
        self.assertEqual(got, ["liba", "libb", "libc"])


class StressCtestTest(unittest.TestCase):
    """scripts/stress-ctest.sh on a test tree of its own: a test that always fails, one that
    fails every other run and one that always passes; the report counts each as it happened."""

    def tree(self):
        root = tempfile.mkdtemp(prefix="stress_ctest_")
        self.addCleanup(shutil.rmtree, root, True)
        counter = os.path.join(root, "runs_seen")
        with open(os.path.join(root, "CTestTestfile.cmake"), "w") as f:
            f.write('add_test(always_passes "/bin/true")\n')
            f.write('add_test(always_fails "/bin/false")\n')
            # Fails on the first, third, ... run: the count of earlier runs is even.
            f.write('add_test(fails_every_other_run "/bin/sh" "-c" '
                    '"n=$(cat %s 2>/dev/null || echo 0); echo $((n + 1)) > %s; [ $((n %% 2)) -eq 1 ]")\n'
                    % (counter, counter))
        return root

    def stress(self, root, *args):
        return subprocess.run(["bash", os.path.join(HERE, "stress-ctest.sh"), "-b", root,
                               "-t", "60", *args], capture_output=True, text=True, timeout=120)

    def test_each_failing_test_is_counted_over_the_runs(self):
        proc = self.stress(self.tree(), "-n", "3", "-j", "2", "--no-load")
        self.assertEqual(proc.returncode, 1, proc.stdout + proc.stderr)
        self.assertIn("stress: 0 of 3 run(s) passed", proc.stdout)
        self.assertRegex(proc.stdout, r"\n  3/3  always_fails  \S+/run-1\.log")
        self.assertRegex(proc.stdout, r"\n  2/3  fails_every_other_run  \S+/run-1\.log")
        self.assertNotIn("always_passes  ", proc.stdout)

    def test_a_clean_selection_passes_and_the_busy_loops_end(self):
        proc = self.stress(self.tree(), "-n", "2", "--", "-R", "always_passes")
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertEqual(proc.stderr, "")  # bash 5.2 called an empty table unbound here once
        self.assertIn("stress: 2 of 2 run(s) passed", proc.stdout)
        pids = proc.stdout.split("(PIDs ", 1)[1].split(")", 1)[0].split()
        self.assertEqual(len(pids), 2, proc.stdout)
        for pid in pids:
            self.assertFalse(os.path.exists("/proc/" + pid + "/status")
                             and "while" in open("/proc/%s/cmdline" % pid).read(),
                             "busy loop %s outlived the stress run" % pid)

    def test_bad_options_are_named(self):
        proc = self.stress(self.tree(), "-n", "zero")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("-n wants a whole number above 0, not 'zero'", proc.stderr)

class DocsTest(unittest.TestCase):
    DOCS = {
        "README.md": ("# Project\n\nSee [the commands](docs/commands.md#periscope-run-the-whole-loop)"
                      " and [an image](docs/shot.png).\n"),
        "docs/README.md": "# Index\n\n- [commands.md](commands.md)\n- [design.md](design.md)\n",
        "docs/commands.md": ("# The `periscope` command\n\n## `periscope run`: the whole loop\n\n"
                             "## Exit codes\n\n## Exit codes\n\n[back](../README.md)\n"),
        "docs/design.md": ("# Design\n\n```sh\n[not a link](nowhere.md)\n```\n\n"
                           "`[code, not a link](nowhere.md)` and [out](https://example.org/x.md)"
                           " and [codes](commands.md#exit-codes-1).\n"),
        "docs/shot.png": "",
    }

    def run_docs(self, extra=None, remove=()):
        content = dict(self.DOCS)
        content.update(extra or {})
        return Tree({k: v for k, v in content.items() if k not in remove}).run("check_docs.py")

    def test_clean_tree_passes(self):
        rc, out = self.run_docs()
        self.assertEqual(rc, 0, out)

    def test_a_link_to_a_missing_file_fails(self):
        rc, out = self.run_docs({"docs/design.md": "# Design\n\nSee [gone](moved.md).\n"})
        self.assertEqual(rc, 1)
        self.assertIn("docs/design.md:3: (moved.md): no file docs/moved.md", out)

    def test_a_link_to_a_missing_heading_fails(self):
        rc, out = self.run_docs({"README.md": "# P\n\n[x](docs/commands.md#periscope-config)\n"})
        self.assertEqual(rc, 1)
        self.assertIn("docs/commands.md has no heading with the anchor #periscope-config", out)

    def test_a_link_within_the_same_document_is_checked(self):
        rc, out = self.run_docs({"docs/design.md": "# Design\n\n## Why\n\n[w](#why) [n](#how)\n"})
        self.assertEqual(rc, 1)
        self.assertIn("docs/design.md has no heading with the anchor #how", out)
        self.assertNotIn("#why", out)

    def test_a_document_missing_from_the_index_fails(self):
        rc, out = self.run_docs({"docs/hardware.md": "# Hardware\n"})
        self.assertEqual(rc, 1)
        self.assertIn("docs/README.md: does not list docs/hardware.md", out)

    def test_no_index_fails(self):
        rc, out = self.run_docs(remove=("docs/README.md",))
        self.assertEqual(rc, 1)
        self.assertIn("docs/README.md: missing", out)

    def test_github_anchors(self):
        import check_docs
        self.assertEqual(check_docs.slug("Start-up: `periscope --version` against `ffmpeg -version`"),
                         "start-up-periscope---version-against-ffmpeg--version")
        self.assertEqual(check_docs.slug("Configuration (`core/config.h`)"), "configuration-coreconfigh")
        self.assertEqual(check_docs.slug("Floors: what may include what"), "floors-what-may-include-what")


if __name__ == "__main__":
    unittest.main()

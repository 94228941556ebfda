#!/usr/bin/env python3
"""check_layers.py on copies of the tree: the tree as it is passes; an upward include planted in
a library, in a layer's tests or towards bench/ fails the check, which names each file and line;
the layer order is the one the copy's CMakeLists.txt says.

    check_layers_test.py ROOT
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

ROOT = None
CHECK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_layers.py")
NOT_COPIED = shutil.ignore_patterns(".git", "build", "build-*", "out", "*.png", "corpus")


def run_check(tree):
    done = subprocess.run([sys.executable, CHECK, tree], capture_output=True, text=True, check=False)
    return done.returncode, done.stdout + done.stderr


def plant(tree, path, include):
    """Inserts `#include "<include>"` after the first #include of `path`; returns its line."""
    full = os.path.join(tree, path)
    with open(full, encoding="utf-8") as f:
        lines = f.readlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("#include"))
    lines.insert(first + 1, f'#include "{include}"\n')
    with open(full, "w", encoding="utf-8") as f:
        f.writelines(lines)
    return first + 2


class CheckLayersTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory(prefix="armbench-layers-")
        self.tree = os.path.join(self.dir.name, "tree")
        shutil.copytree(ROOT, self.tree, ignore=NOT_COPIED, symlinks=True)

    def tearDown(self):
        self.dir.cleanup()

    def test_the_tree_as_it_is_has_no_upward_include(self):
        code, out = run_check(self.tree)
        self.assertEqual(code, 0, out)
        self.assertIn("no upward include", out)

    def test_a_library_including_a_higher_layer_fails_naming_the_file_and_line(self):
        line = plant(self.tree, "scenes/plant.h", "sim/simulation.h")
        code, out = run_check(self.tree)
        self.assertEqual(code, 1, out)
        self.assertIn(f'scenes/plant.h:{line}: #include "sim/simulation.h": scenes/ includes sim/',
                      out)
        self.assertIn("1 upward include(s)", out)

    def test_every_upward_include_is_listed(self):
        lines = [plant(self.tree, "controllers/pd.cc", "scenes/plant.h"),
                 plant(self.tree, "sim/metrics.cc", "armbench/v1/armbench.pb.h"),
                 plant(self.tree, "base/check.h", "controllers/controller.h")]
        code, out = run_check(self.tree)
        self.assertEqual(code, 1, out)
        self.assertIn(f'controllers/pd.cc:{lines[0]}: #include "scenes/plant.h"', out)
        # The generated proto headers belong to proto/ (proto/armbench/v1/armbench.proto).
        self.assertIn(f'sim/metrics.cc:{lines[1]}: #include "armbench/v1/armbench.pb.h": sim/ '
                      "includes proto/", out)
        self.assertIn(f'base/check.h:{lines[2]}: #include "controllers/controller.h"', out)
        self.assertIn("3 upward include(s)", out)

    def test_a_layers_test_reaching_above_its_layer_fails(self):
        line = plant(self.tree, "tests/scenes/expression_test.cc", "scenarios/presets.h")
        code, out = run_check(self.tree)
        self.assertEqual(code, 1, out)
        self.assertIn(f'tests/scenes/expression_test.cc:{line}: #include "scenarios/presets.h": '
                      "tests/scenes/ includes scenarios/", out)

    def test_a_library_including_tests_or_bench_fails(self):
        tests_line = plant(self.tree, "sim/metrics.cc", "tests/sim/helpers.h")
        bench_line = plant(self.tree, "client/table.cc", "bench/loopback.h")
        code, out = run_check(self.tree)
        self.assertEqual(code, 1, out)
        self.assertIn(f'sim/metrics.cc:{tests_line}: #include "tests/sim/helpers.h": sim/ '
                      "includes tests/sim/", out)
        self.assertIn(f'client/table.cc:{bench_line}: #include "bench/loopback.h": client/ '
                      "includes the top", out)

    def test_the_order_is_read_from_the_top_cmakelists(self):
        path = os.path.join(self.tree, "CMakeLists.txt")
        with open(path, encoding="utf-8") as f:
            text = f.read()
        listed = re.search(r"set\(ARMBENCH_LAYERS([^)]*)\)", text)
        layers = listed.group(1).split()
        layers.remove("sim")
        layers.insert(layers.index("scenes"), "sim")  # sim below scenes
        with open(path, "w", encoding="utf-8") as f:
            f.write(text[:listed.start(1)] + " " + " ".join(layers) + text[listed.end(1):])
        code, out = run_check(self.tree)
        self.assertEqual(code, 1, out)
        # sim/simulation.cc includes scenes/ headers, now above it.
        self.assertRegex(out, r'sim/simulation\.cc:\d+: #include "scenes/fault_model\.h": sim/ '
                              r"includes scenes/, above it")
        self.assertIn("the layers, lowest first: " + " → ".join(layers), out)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    ROOT = os.path.abspath(sys.argv.pop(1))
    unittest.main()

#!/usr/bin/env python3
"""scripts/approach.py against flows whose end is known: an exact exponential approach and an exact
constant deceleration must give back their steady velocity; overlapping windows are dropped; a bad
line is named by file and line."""
import importlib.util
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "approach.py")
spec = importlib.util.spec_from_file_location("approach", SCRIPT)
approach = importlib.util.module_from_spec(spec)
spec.loader.exec_module(approach)


def windows_text(v_of_t, edges, holdup=19.0):
    lines = []
    for a, b in zip(edges, edges[1:]):
        v = v_of_t((a + b) / 2)
        lines.append(f"[{a:g},{b:g}] n=50 Q_p={holdup * v:.6f} (1x) Q_layer={2.5 * holdup * v:.6f} (1x) "
                     f"thick=9.9 v_mean={v:.9f} a=0.01 KEr=40")
    return "\n".join(lines) + "\n"


class Approach(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="approach_test_")
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)

    def run_script(self, text, *args):
        path = os.path.join(self.dir, "windows.txt")
        with open(path, "w") as f:
            f.write(text)
        return subprocess.run([sys.executable, SCRIPT, *args, path], capture_output=True, text=True), path

    def test_an_exponential_approach_gives_its_limit(self):
        edges = [80 + 5 * k for k in range(25)]
        t0 = (edges[0] + edges[1]) / 2
        t = [(a + b) / 2 for a, b in zip(edges, edges[1:])]
        v = [8.0 - 3.0 * math.exp(-(x - t0) / 100.0) for x in t]
        (ssr, T, v_inf, amp), lo, hi, rms = approach.exponential_fit(t, v)
        self.assertAlmostEqual(T, 100.0, delta=1e-9)  # on the scan's grid
        self.assertAlmostEqual(v_inf, 8.0, delta=1e-9)
        self.assertAlmostEqual(amp, 3.0, delta=1e-9)
        self.assertLess(rms, 1e-9)

    def test_a_constant_deceleration_levels_off_at_its_vertex(self):
        edges = [80 + 5 * k for k in range(25)]
        t = [(a + b) / 2 for a, b in zip(edges, edges[1:])]
        v = [7.0 - 1e-4 * (x - 250.0) ** 2 for x in t]
        c0, c1, c2, tm, ssr = approach.quadratic_fit(t, v)
        self.assertAlmostEqual(tm - c1 / (2 * c2), 250.0, delta=1e-6)
        self.assertAlmostEqual(c0 - c1 * c1 / (4 * c2), 7.0, delta=1e-9)
        done, _ = self.run_script(windows_text(lambda x: 7.0 - 1e-4 * (x - 250.0) ** 2, edges), "--from", "80",
                                  "--q0", "19")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("levels off at t* = 250 tau, v = 7.000: <Q_p> = 133.0 = 7.00x", done.stdout)

    def test_a_level_flow_has_no_approach_to_resolve(self):
        edges = [180 + 5 * k for k in range(10)]
        wobble = [0.03, -0.02, 0.01, -0.03, 0.02, 0.0, -0.01, 0.02, -0.02]
        done, _ = self.run_script(windows_text(lambda x: 6.8 + wobble[int((x - 180) // 5)], edges), "--from", "180")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("exponential: no approach to resolve", done.stdout)
        self.assertIn("mean v = 6.800", done.stdout)

    def test_overlapping_and_early_windows_are_dropped(self):
        rows = [(62.9, 76.4, 1, 1, 1), (76.4, 83.9, 2, 2, 2), (76.4, 78, 3, 3, 3), (78, 80, 4, 4, 4),
                (70, 75, 5, 5, 5)]
        self.assertEqual([r[2] for r in approach.non_overlapping(rows, 76.4)], [3, 4])

    def test_a_window_line_without_the_velocity_is_named(self):
        done, path = self.run_script("[80,85] n=50 Q_p=100.0 thick=9.9\n")
        self.assertNotEqual(done.returncode, 0)
        self.assertIn(f"{path}:1: a window line without v_mean=", done.stderr)


if __name__ == "__main__":
    unittest.main()

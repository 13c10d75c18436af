#!/usr/bin/env python3
"""scripts/windows.py against a stand-in for `powderflow analyze` whose window means are known: the
printed ratios, the least-squares acceleration of a linear velocity, and the drain-plane crossings
at each window's end (printed only where the trajectory records them)."""
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "windows.py")

# Writes OUT/summary.json and OUT/instants.csv for `analyze RUN --from A --to B -o OUT --force`:
# instants every 0.5 tau over [A, B], v = 2 + 0.5 t, crossings = 10 t (if WITH_CROSSINGS is set).
FAKE_ANALYZE = r'''#!/usr/bin/env python3
import json, os, sys
args = sys.argv[1:]
a, b, out = float(args[args.index("--from") + 1]), float(args[args.index("--to") + 1]), args[args.index("-o") + 1]
os.makedirs(out, exist_ok=True)
m = lambda x: {"mean": x}
summary = {"flow": {"flow_rate_bulk": m(58.8), "flow_rate_layer": m(26.2), "thickness": m(9.5),
                    "slip_velocity": m(0.5), "surface_velocity": m(5.0)},
           "contacts": {k: m(1.0) for k in ("n_pp", "n_pl", "n_ll", "n_pb", "n_lb")},
           "coverage": {"mean": m(0.3), "free_lubricant": m(100.0)},
           "fallen": m(7.0), "kinetic_energy": {"rotational": m(40.0)}}
json.dump(summary, open(os.path.join(out, "summary.json"), "w"))
crossings = bool(os.environ.get("WITH_CROSSINGS"))
with open(os.path.join(out, "instants.csv"), "w") as f:
    f.write("time,mean_velocity_bulk" + (",drain_crossings" if crossings else "") + "\n")
    t = a
    while t <= b + 1e-9:
        f.write(f"{t},{2 + 0.5 * t}" + (f",{10 * t}" if crossings else "") + "\n")
        t += 0.5
'''


class Windows(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="windows_test_")
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)
        self.fake = os.path.join(self.dir, "powderflow")
        with open(self.fake, "w") as f:
            f.write(FAKE_ANALYZE)
        os.chmod(self.fake, os.stat(self.fake).st_mode | stat.S_IXUSR)
        self.run_file = os.path.join(self.dir, "run.h5")
        open(self.run_file, "w").close()

    def windows(self, *edges, crossings):
        env = dict(os.environ, POWDERFLOW=self.fake)
        env.pop("WITH_CROSSINGS", None)
        if crossings:
            env["WITH_CROSSINGS"] = "1"
        return subprocess.run([sys.executable, SCRIPT, "--q0", "29.4", "--ql0", "52.4", self.run_file,
                               *map(str, edges)], capture_output=True, text=True, env=env)

    def test_each_window_gives_its_ratios_slope_and_crossings_at_its_end(self):
        done = self.windows(0, 5, 12, crossings=True)
        self.assertEqual(done.returncode, 0, done.stderr)
        lines = done.stdout.splitlines()
        self.assertEqual(len(lines), 2, done.stdout)
        for line, (a, b) in zip(lines, [(0, 5), (5, 12)]):
            self.assertTrue(line.startswith(f"[{a},{b}] n={int(2 * (b - a)) + 1} "), line)
            self.assertIn("Q_p=58.8 (2.00x)", line)
            self.assertIn("Q_layer=26.2 (0.50x)", line)
            self.assertIn("vb/vs=0.100", line)
            self.assertIn(f"v_mean={2 + 0.5 * (a + b) / 2:.2f} a=0.500", line)
            self.assertTrue(line.endswith(f" crossed={10 * b}"), line)

    def test_a_trajectory_without_crossings_prints_none(self):
        done = self.windows(0, 5, crossings=False)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertNotIn("crossed=", done.stdout)
        self.assertTrue(re.search(r" KEr=40$", done.stdout.strip()), done.stdout)

    def test_edges_that_do_not_increase_are_refused(self):
        done = self.windows(0, 5, 5, crossings=True)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("edges must increase", done.stderr)


if __name__ == "__main__":
    unittest.main()

#!/usr/bin/env python3
"""scripts/copy_back.py on a scratch sweep folder and its committed copy: the parked case's small files
and checkpoint come back, its trajectories and in-flight writes do not, both folders' log lines are kept
in time order, the committed scene path stays, and a case whose run is in flight changes nothing."""
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "copy_back.py")
CASE = "case_lubricant.number_ratio=200"


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


class CopyBack(unittest.TestCase):
    def setUp(self):
        self.root = pathlib.Path(tempfile.mkdtemp(prefix="copy_back_test_"))
        self.addCleanup(shutil.rmtree, self.root, ignore_errors=True)
        self.scratch, self.main = self.root / "scratch", self.root / "main"
        s = self.scratch / CASE
        write(s / "carry" / "checkpoint.h5", "checkpoint at 200 tau")
        write(s / "carry" / "segment-000001002500" / "summary.json", "{\"a\": 1}")
        write(s / "segment-000001002500.h5", "a trajectory")
        write(s / "run.h5", "another trajectory")
        write(s / "wall.json", "{\"runs\": [2]}")
        write(s / "wall.json.partial", "{\"runs\": [2, 3")
        write(s / "scene.ini", "[run]\n")
        write(self.scratch / "sweep.json", "{\n  \"scene\": \"/scratch/examples/seed.ini\",\n  \"values\": [0, 200]\n}\n")
        write(self.scratch / "sweep.log",
              "2026-01-01T10:00:00Z case_lubricant.number_ratio=200: continuing from carry/checkpoint.h5 (t = 147 tau)\n"
              "2026-01-01T12:00:00Z case_lubricant.number_ratio=200: stopped at t = 200 tau after 7200 s\n"
              "2026-01-01T12:00:05Z case_lubricant.number_ratio=200: parked at t = 200 tau: carry/checkpoint.h5\n")
        m = self.main / CASE
        write(m / "carry" / "checkpoint.h5", "checkpoint at 147 tau")
        write(m / "windows-old.txt", "kept")
        write(self.main / "sweep.json", "{\n  \"scene\": \"/work/main/examples/seed.ini\",\n  \"values\": [0]\n}\n")
        write(self.main / "sweep.log",
              "2026-01-01T11:00:00Z case_lubricant.number_ratio=0: skipped (finished)\n")
        self.console = self.root / "run-session32.log"
        write(self.console, "progress lines\n")

    def run_script(self, *extra):
        return subprocess.run([sys.executable, SCRIPT, str(self.scratch), str(self.main), CASE, *extra],
                              capture_output=True, text=True)

    def tree(self, folder):
        return {str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}

    def test_a_parked_case_comes_back_without_its_trajectories(self):
        r = self.run_script("--log", str(self.console))
        self.assertEqual(r.returncode, 0, r.stderr)
        m = self.main / CASE
        self.assertEqual((m / "carry" / "checkpoint.h5").read_text(), "checkpoint at 200 tau")
        self.assertEqual((m / "carry" / "segment-000001002500" / "summary.json").read_text(), "{\"a\": 1}")
        self.assertEqual((m / "wall.json").read_text(), "{\"runs\": [2]}")
        self.assertEqual((m / "run-session32.log").read_text(), "progress lines\n")
        self.assertEqual((m / "windows-old.txt").read_text(), "kept")
        for left in ("segment-000001002500.h5", "run.h5", "wall.json.partial"):
            self.assertFalse((m / left).exists(), left)
        self.assertEqual(list(self.main.rglob("*.partial")), [])

    def test_both_logs_are_kept_in_time_order_and_the_committed_scene_stays(self):
        self.assertEqual(self.run_script().returncode, 0)
        lines = (self.main / "sweep.log").read_text().splitlines()
        self.assertEqual([line[11:19] for line in lines], ["10:00:00", "11:00:00", "12:00:00", "12:00:05"])
        self.assertIn("number_ratio=0: skipped", lines[1])
        text = (self.main / "sweep.json").read_text()
        self.assertIn("\"scene\": \"/work/main/examples/seed.ini\"", text)
        self.assertIn("\"values\": [0, 200]", text)
        # Copying back twice adds no line.
        self.assertEqual(self.run_script().returncode, 0)
        self.assertEqual((self.main / "sweep.log").read_text().splitlines(), lines)

    def test_a_run_in_flight_is_refused_and_nothing_changes(self):
        with open(self.scratch / "sweep.log", "a") as f:
            f.write("2026-01-01T13:00:00Z case_lubricant.number_ratio=200: continuing from carry/checkpoint.h5 "
                    "(t = 200 tau) into a new run.h5\n")
        before = self.tree(self.main)
        r = self.run_script()
        self.assertEqual(r.returncode, 1)
        self.assertIn("sweep.log: the last line of " + CASE + " is \"continuing from", r.stderr)
        self.assertIn("SIGTERM", r.stderr)
        self.assertEqual(self.tree(self.main), before)

    def test_a_missing_checkpoint_is_named(self):
        (self.scratch / CASE / "carry" / "checkpoint.h5").unlink()
        before = self.tree(self.main)
        r = self.run_script()
        self.assertEqual(r.returncode, 1)
        self.assertIn(str(self.scratch / CASE / "carry" / "checkpoint.h5") + ": not found", r.stderr)
        self.assertEqual(self.tree(self.main), before)


if __name__ == "__main__":
    unittest.main()

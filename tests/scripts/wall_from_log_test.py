#!/usr/bin/env python3
"""scripts/wall_from_log.py on a sweep.log whose runs are known: a stopped run, a finished run and a run
killed and parked later are timed as logged (the last to its park line), a run still open is not counted,
and an existing wall.json is never replaced."""
import json
import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "wall_from_log.py"
A, B = "case_lubricant.number_ratio=0", "case_lubricant.number_ratio=300"
LOG = f"""2026-01-01T10:00:00Z {A}: running
2026-01-01T10:00:00Z {B}: running
2026-01-01T10:30:00Z {A}: stopped at t = 12.5 tau after 1799.5 s
2026-01-01T10:30:01Z {A}: parked at t = 12.5 tau: carry/checkpoint.h5
2026-01-01T11:00:00Z {B}: parked at t = 40 tau: carry/checkpoint.h5 (no steady window yet: no analysis)
2026-01-01T11:00:05Z {A}: continuing from carry/checkpoint.h5 (t = 12.5 tau) into a new run.h5
2026-01-01T12:00:05Z {A}: run finished in 3600 s
2026-01-01T12:00:06Z {B}: continuing from carry/checkpoint.h5 (t = 40 tau) into a new run.h5
"""


class WallFromLog(unittest.TestCase):
    def setUp(self):
        self.dir = pathlib.Path(tempfile.mkdtemp(prefix="wall_from_log_test_"))
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)
        (self.dir / "sweep.log").write_text(LOG)
        for case in (A, B):
            (self.dir / case).mkdir()

    def run_script(self, *args):
        return subprocess.run([sys.executable, str(SCRIPT), str(self.dir), *args], capture_output=True, text=True)

    def test_runs_are_timed_as_logged(self):
        r = self.run_script("--write")
        self.assertEqual(r.returncode, 0, r.stderr)
        a = json.loads((self.dir / A / "wall.json").read_text())["runs"]
        self.assertEqual([(x["from_time"], x.get("to_time"), x["wall_seconds"]) for x in a],
                         [(0.0, 12.5, 1799.5), (12.5, None, 3600.0)])
        self.assertTrue(a[1]["ended"].startswith("finished 2026-01-01T12:00:05Z"))
        b = json.loads((self.dir / B / "wall.json").read_text())["runs"]
        self.assertEqual(len(b), 1)  # the run started at 12:00:06 is still open
        self.assertEqual((b[0]["from_time"], b[0]["to_time"], b[0]["wall_seconds"]), (0.0, 40.0, 3600.0))
        self.assertIn("upper bound", b[0]["ended"])
        self.assertIn("sweep.log:8 has no end line yet", r.stdout)
        self.assertIn(f"{A}: 2 runs, 5400 s", r.stdout)

    def test_an_existing_record_is_kept(self):
        (self.dir / A / "wall.json").write_text("{\"runs\": []}\n")
        r = self.run_script("--write")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual((self.dir / A / "wall.json").read_text(), "{\"runs\": []}\n")
        self.assertIn("kept (already recorded)", r.stdout)

    def test_without_write_nothing_is_written(self):
        self.assertEqual(self.run_script().returncode, 0)
        self.assertFalse((self.dir / A / "wall.json").exists())

    def test_a_folder_without_a_log_is_named(self):
        (self.dir / "sweep.log").unlink()
        r = self.run_script()
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(str(self.dir / "sweep.log") + ": no such file", r.stderr)


if __name__ == "__main__":
    unittest.main()

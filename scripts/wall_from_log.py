#!/usr/bin/env python3
"""Backfill case/wall.json from a sweep folder's sweep.log.

Sweep folders written before the sweep recorded each run of a case (session 31)
have only the last run's wall time in case.json, so for a case run in pieces
(carried across sessions) their report's "wall time of the runs" is too small.
This rebuilds the record from the log's start and end lines:

  CASE: running | CASE: continuing from ... (t = T tau) ...      a run starts
  CASE: stopped at t = T tau after S s                         ends, S seconds
  CASE: run finished in S s                                    ends, S seconds
  CASE: parked at t = T tau ...   (with no end line before it) killed at once (-9),
        parked later by --park: timed from the start line to the park line, an upper bound

Usage: scripts/wall_from_log.py SWEEP_DIR [--write]
Prints each case's runs and total; with --write, writes wall.json for every case
that has none (an existing record is never replaced). Run it before an older folder
is continued by the current binary, which appends to wall.json.
"""
import json
import pathlib
import re
import sys
from datetime import datetime

from sweep_log import case_lines, starts_a_run

START_T = re.compile(r"\(t = ([0-9.eE+-]+) tau")
STOPPED = re.compile(r"^stopped at t = ([0-9.eE+-]+) tau after ([0-9.eE+-]+) s$")
FINISHED = re.compile(r"^run finished in ([0-9.eE+-]+) s$")
PARKED = re.compile(r"^parked at t = ([0-9.eE+-]+) tau")


def stamp(text):
    return datetime.strptime(text, "%Y-%m-%dT%H:%M:%SZ")


def runs_from_log(log_path):
    runs = {}   # case -> list of runs
    open_run = {}  # case -> the run started and not yet ended
    for number, when, case, what in case_lines(log_path.read_text()):
        where = f"{log_path.name}:{number}"
        if starts_a_run(what):
            t = START_T.search(what)
            open_run[case] = {"from_time": float(t.group(1)) if t else 0.0, "start": when, "line": where}
            continue
        run = open_run.get(case)
        if run is None:
            continue
        record = {"from_time": run["from_time"]}
        if s := STOPPED.match(what):
            record.update(to_time=float(s.group(1)), wall_seconds=float(s.group(2)),
                          ended="stopped " + when)
        elif f := FINISHED.match(what):
            record.update(wall_seconds=float(f.group(1)), ended="finished " + when)
        elif p := PARKED.match(what):
            record.update(to_time=float(p.group(1)),
                          wall_seconds=(stamp(when) - stamp(run["start"])).total_seconds(),
                          ended="killed; parked " + when + " (timed to the park: an upper bound)")
        else:
            continue
        record["source"] = f"{run['line']} to line {number}"
        runs.setdefault(case, []).append(record)
        del open_run[case]
    return runs, open_run


def main(argv):
    if len(argv) < 2 or argv[1].startswith("-"):
        sys.exit(__doc__)
    folder = pathlib.Path(argv[1])
    log = folder / "sweep.log"
    if not log.is_file():
        sys.exit(f"{log}: no such file (expected a sweep folder)")
    runs, still_open = runs_from_log(log)
    for case in sorted(runs, key=lambda c: (len(c), c)):
        total = sum(r["wall_seconds"] for r in runs[case])
        print(f"{case}: {len(runs[case])} runs, {total:.0f} s = {total / 3600:.2f} h")
        if "--write" not in argv:
            continue
        target = folder / case / "wall.json"
        if not target.parent.is_dir():
            print(f"  {case}: no such folder")
        elif target.exists():
            print(f"  {target}: kept (already recorded)")
        else:
            target.write_text(json.dumps({"runs": runs[case]}, indent=2) + "\n")
            print(f"  wrote {target}")
    for case, run in still_open.items():
        print(f"{case}: a run started at {run['line']} has no end line yet (running now?): not counted")


if __name__ == "__main__":
    main(sys.argv)

#!/usr/bin/env python3
"""Copy a parked case from a scratch copy of a sweep folder back into the committed one.

Long cases run from a scratch copy (their trajectories are gigabytes and are not
committed) and are parked by SIGTERM; what continues them elsewhere is small. This
copies, from SCRATCH/CASE to MAIN/CASE:
  - every file except the .h5 trajectories (segment-STEP.h5, run.h5), and except
    *.partial (a write in flight);
  - CASE/carry/checkpoint.h5, the state the next run continues from;
and merges SCRATCH/sweep.log into MAIN/sweep.log (the union of their lines, in
timestamp order: lines written in either folder since the copy are kept), and
writes MAIN/sweep.json from SCRATCH's with MAIN's scene path (the scratch copy's
scene path names a scratch file). Each --log FILE (the run's console log) is
copied into MAIN/CASE.

It refuses, changing nothing, while the case's last line in SCRATCH/sweep.log
starts a run (the run is in flight, or was killed and not parked yet).

Usage: scripts/copy_back.py SCRATCH_SWEEP MAIN_SWEEP CASE [--log FILE ...]
"""
import argparse
import pathlib
import re
import shutil
import sys

from sweep_log import case_lines, starts_a_run

SCENE = re.compile(r'"scene": "(.*?)"')


def fail(message):
    print("copy_back.py: " + message, file=sys.stderr)
    sys.exit(1)


def last_line_of(log, case):
    last = None
    for _, _, line_case, what in case_lines(log.read_text()):
        if line_case == case:
            last = what
    return last


def files_to_copy(case_dir):
    checkpoint = pathlib.Path("carry", "checkpoint.h5")
    for f in sorted(case_dir.rglob("*")):
        rel = f.relative_to(case_dir)
        if f.is_dir() or f.name.endswith(".partial"):
            continue
        if f.suffix == ".h5" and rel != checkpoint:
            continue
        yield rel


def merged_log(main_lines, scratch_lines):
    # ISO timestamps sort as text; the sort is stable, so lines of one second keep their order.
    seen, lines = set(), []
    for line in main_lines + scratch_lines:
        if line not in seen:
            seen.add(line)
            lines.append(line)
    return sorted(lines, key=lambda line: line.split(" ", 1)[0])


# A kill mid-copy leaves a .partial beside the committed file, never half of it.
def write_atomically(path, text):
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    partial.replace(path)


def copy_atomically(source, path):
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    shutil.copy2(source, partial)
    partial.replace(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scratch", type=pathlib.Path)
    parser.add_argument("main", type=pathlib.Path)
    parser.add_argument("case")
    parser.add_argument("--log", type=pathlib.Path, action="append", default=[])
    args = parser.parse_args()

    case_dir = args.scratch / args.case
    for path in (case_dir / "carry" / "checkpoint.h5", args.scratch / "sweep.log", args.scratch / "sweep.json",
                 args.main / "sweep.json"):
        if not path.is_file():
            fail(f"{path}: not found (expected a parked case of a sweep folder)")
    for log in args.log:
        if not log.is_file():
            fail(f"{log}: not found (--log names the run's console log)")
    last = last_line_of(args.scratch / "sweep.log", args.case)
    if last is None:
        fail(f"{args.scratch / 'sweep.log'}: no line for {args.case}")
    if starts_a_run(last):
        fail(f"{args.scratch / 'sweep.log'}: the last line of {args.case} is \"{last[:80]}\": its run is in "
             "flight or was killed; stop it with SIGTERM (or park it with `powderflow sweep ... --park`) first")
    main_scene = SCENE.search((args.main / "sweep.json").read_text())
    if main_scene is None:
        fail(f"{args.main / 'sweep.json'}: no \"scene\" key")
    scratch_json = (args.scratch / "sweep.json").read_text()
    if SCENE.search(scratch_json) is None:
        fail(f"{args.scratch / 'sweep.json'}: no \"scene\" key")

    for rel in files_to_copy(case_dir):
        copy_atomically(case_dir / rel, args.main / args.case / rel)
        print(pathlib.Path(args.case, rel))
    for log in args.log:
        copy_atomically(log, args.main / args.case / log.name)
        print(pathlib.Path(args.case, log.name))
    main_log = args.main / "sweep.log"
    lines = merged_log(main_log.read_text().splitlines() if main_log.exists() else [],
                       (args.scratch / "sweep.log").read_text().splitlines())
    write_atomically(main_log, "\n".join(lines) + "\n")
    scene = f'"scene": "{main_scene.group(1)}"'
    write_atomically(args.main / "sweep.json", SCENE.sub(lambda _: scene, scratch_json, count=1))
    print("sweep.log (merged), sweep.json (scene " + main_scene.group(1) + ")")


if __name__ == "__main__":
    main()

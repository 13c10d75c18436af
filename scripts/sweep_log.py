"""The lines `powderflow sweep` writes to DIR/sweep.log, for the scripts that read it.

A case's line is `STAMP CASE: WHAT`: an ISO-8601 UTC stamp, the case folder's name
and a message. A run starts with `running` or `continuing from ... (t = T tau) ...`
(apps/sweep/sweep.cpp writes them and reads them back the same way for its wall-time record).
"""
import re

LINE = re.compile(r"^(\S+) (case_\S+?): (.*)$")


def case_lines(text):
    """(line number, stamp, case, what) for each case line of a sweep.log's text."""
    for number, line in enumerate(text.splitlines(), 1):
        if m := LINE.match(line):
            yield (number, *m.groups())


def starts_a_run(what):
    return what == "running" or what.startswith("continuing from ")

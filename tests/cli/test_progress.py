#!/usr/bin/env python3
"""The progress line of `jamflow run` in a log file and on a terminal (src/jamflow/run.cpp).

  python3 test_progress.py JAMFLOW_BIN WORK_DIR
With stderr redirected to a file, a short run writes plain newline-terminated lines: no carriage return, the
final "strain 0.700 / 0.700" progress line and the "done" line. With stderr on a terminal (a pseudo-terminal
here) the progress line is still rewritten in place with "\r".
"""

import os
import pty
import re
import subprocess
import termios

import jfcli
from jfcli import fast, set_args

CFG = fast(output__snapshot_every=0, output__checkpoint_every=0)
CR = b"\r"
FINAL = re.compile(r"^jamflow: strain ([0-9.]+) / \1  ETA ")  # the last progress line (strain counts the warm-up)


def main():
    jf, work, _ = jfcli.main_args()
    work = jfcli.fresh_dir(os.path.join(work, "progress"))
    rep = jfcli.Report("progress")

    log = os.path.join(work, "stderr.log")
    with open(log, "wb") as err:
        rc = subprocess.run(jf.cmd("run", "-o", os.path.join(work, "file"), *set_args(CFG), "--threads", 1),
                            stdout=subprocess.DEVNULL, stderr=err, timeout=120).returncode
    text = jfcli.read_bytes(log)
    problems = []
    if rc != 0:
        problems.append(f"exit {rc}: {text.decode(errors='replace').strip()}")
    if b"\r" in text:
        problems.append(f"{text.count(CR)} carriage return(s) in the log")
    if not text.endswith(b"\n"):
        problems.append("the log does not end with a newline")
    lines = text.decode(errors="replace").splitlines()
    if not any(FINAL.match(l) for l in lines):
        problems.append("no final progress line 'jamflow: strain X / X  ETA ...'")
    if not any(l.startswith("jamflow: done:") for l in lines):
        problems.append("no 'jamflow: done:' line")
    if any(not l.strip() for l in lines):
        problems.append("empty lines in the log")
    rep.check("file", problems, f"{len(lines)} lines, no carriage return")

    # On a terminal: the in-place line.
    master, slave = pty.openpty()
    attrs = termios.tcgetattr(slave)
    attrs[1] &= ~termios.OPOST  # no "\n" -> "\r\n" translation: every "\r" read is jamflow's own
    termios.tcsetattr(slave, termios.TCSANOW, attrs)
    try:
        p = subprocess.Popen(jf.cmd("run", "-o", os.path.join(work, "tty"), *set_args(CFG), "--threads", 1),
                             stdout=subprocess.DEVNULL, stderr=slave)
        os.close(slave)
        chunks = []
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO: the terminal's other side is closed (the run ended)
                break
            if not data:
                break
            chunks.append(data)
        rc = p.wait(timeout=120)
    finally:
        os.close(master)
    out = b"".join(chunks)
    problems = []
    if rc != 0:
        problems.append(f"exit {rc}: {out.decode(errors='replace').strip()}")
    if not re.search(CR + FINAL.pattern.lstrip("^").encode(), out):
        problems.append("no in-place progress line ('\\rjamflow: strain X / X  ETA ...') on the terminal")
    rep.check("terminal", problems, "progress rewritten in place")
    return rep.finish()


if __name__ == "__main__":
    raise SystemExit(main())

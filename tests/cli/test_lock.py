"""One writer per run directory (issue "Reliability", item 1; docs/reliability.md).

  python3 test_lock.py JAMFLOW_BIN WORK_DIR CASE

Each case starts a long writer A (a run, or a study whose point runs), waits until it is stepping, then tries a
second writer B that must get exit 2 and one line naming A's pid, with A's files untouched:
  run_run        B = `run -o D --force` while A runs in D
  run_resume     B = `run -o D --resume` while A runs in D
  analyze_run    B = `analyze D` (in place) while A writes D
  study_run      B = `run -o POINT --resume` while a study runs POINT, and a second `study --resume` of the study
  stale          A killed with SIGKILL leaves its lock file; `--resume` then starts (the lock died with A)
  race           two `run -o NEW` started at the same moment: one finishes (exit 0) and the other gets exit 2;
                 the result is a clean run (no NUL bytes in thermo.csv, a valid summary.json), no lock file left
Exit 0 pass, 1 fail.
"""

import glob
import json
import os
import signal
import subprocess
import sys
import time

import jfcli

BIN, WORK, CASE = sys.argv[1], sys.argv[2], sys.argv[3]
jf = jfcli.Jamflow(BIN)
problems = []

# A writer that runs for minutes unless killed: N = 2000, one thread, a frame and a checkpoint now and then.
LONG = {"system.n": "2000", "shear.rate": "0.1", "run.warmup_strain": "0.05", "run.strain": "1000",
        "output.checkpoint_every": "0.05", "output.snapshot_every": "0.05"}


def expect_refused(args, holder_pid, what):
    rc, out, err = jf.run(*args, timeout=60)
    lines = [l for l in err.splitlines() if l.strip()]
    ok = rc == 2 and len(lines) == 1 and "in use" in lines[0] and f"pid {holder_pid}" in lines[0]
    print(("ok   " if ok else "FAIL ") + f"{what}: rc {rc}, {lines}")
    if not ok:
        problems.append(what)


def wait_stepping(path, proc, seconds=60):
    """Until `path` (a thermo.csv) has a data row, or the process ended."""
    end = time.time() + seconds
    while time.time() < end:
        if proc.poll() is not None:
            problems.append(f"the writer ended early (rc {proc.returncode}): {proc.stderr.read() if proc.stderr else ''}")
            return False
        if os.path.exists(path) and os.path.getsize(path) > 0 and open(path).read().count("\n") >= 2:
            return True
        time.sleep(0.1)
    problems.append(f"{path} got no data row in {seconds} s")
    return False


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
        proc.wait()


def start_run(d, extra=()):
    return jf.start("run", "-o", d, "--quiet", "--threads", "1", *jfcli.set_args(LONG), *extra)


def case_run(other):
    d = jfcli.remove(os.path.join(WORK, f"lock_{CASE}"))
    a = start_run(d)
    try:
        if not wait_stepping(os.path.join(d, "thermo.csv"), a):
            return
        before = os.path.getsize(os.path.join(d, "thermo.csv"))
        expect_refused(other(d), a.pid, f"{other(d)[0]} {other(d)[-1]} while a run writes the directory")
        time.sleep(0.5)
        after = os.path.getsize(os.path.join(d, "thermo.csv"))
        if not (after >= before and a.poll() is None):
            problems.append(f"the first run was disturbed (thermo.csv {before} -> {after} bytes, rc {a.poll()})")
    finally:
        stop(a)


def case_study():
    s = jfcli.remove(os.path.join(WORK, "lock_study"))
    spec = os.path.join(WORK, "lock_study.toml")
    with open(spec, "w") as f:
        f.write("[run]\ndt = 0.02\n[output]\nthermo_every = 0.01\ncheckpoint_every = 0.05\n"
                "[study]\nrates = [1e-1]\nsizes = [2000]\nseeds = [1]\nfirst_warmup_strain = 0.05\n"
                "strains = [1000.0]\nwarmup_strains = [0.05]\nsnapshot_every = [0.0]\n")
    a = jf.start("study", spec, "-o", s, "--jobs", "1", "--no-figures", "--quiet")
    try:
        end = time.time() + 60
        points = []
        while time.time() < end and not points and a.poll() is None:
            points = [os.path.dirname(p) for p in glob.glob(os.path.join(s, "**", "thermo.csv"), recursive=True)]
            time.sleep(0.1)
        if not points:
            problems.append(f"the study's point never started (rc {a.poll()})")
            return
        wait_stepping(os.path.join(points[0], "thermo.csv"), a)
        expect_refused(["run", "-o", points[0], "--resume"], a.pid, "run --resume of a point the study is running")
        expect_refused(["study", spec, "-o", s, "--resume", "--no-figures"], a.pid, "a second study of the same directory")
    finally:
        stop(a)


def case_stale():
    d = jfcli.remove(os.path.join(WORK, "lock_stale"))
    a = start_run(d)
    if not wait_stepping(os.path.join(d, "thermo.csv"), a):
        stop(a)
        return
    time.sleep(1.0)  # past the first checkpoint (every 0.05 strain = 25 steps)
    stop(a)
    left = os.path.exists(os.path.join(d, ".jamflow.lock"))
    b = jf.start("run", "-o", d, "--resume", "--quiet", "--threads", "1")
    try:
        size0 = os.path.getsize(os.path.join(d, "thermo.csv"))
        end = time.time() + 30
        grew = False
        while time.time() < end and b.poll() is None and not grew:
            grew = os.path.getsize(os.path.join(d, "thermo.csv")) > size0
            time.sleep(0.1)
        ok = grew and b.poll() is None
        print(("ok   " if ok else "FAIL ") + f"--resume after SIGKILL (lock file left: {left}) continues the run "
              f"(rc {b.poll()})")
        if not ok:
            problems.append(f"resume after kill -9 did not continue: rc {b.poll()}, {b.stderr.read() if b.poll() is not None else ''}")
    finally:
        stop(b)


def case_race():
    for attempt in range(3):
        d = jfcli.remove(os.path.join(WORK, f"lock_race{attempt}"))
        args = ["run", "-o", d, "--quiet", "--threads", "1", *jfcli.set_args(jfcli.FAST)]
        procs = [jf.start(*args), jf.start(*args)]
        results = [(p.wait(), p.stderr.read()) for p in procs]
        rcs = sorted(r for r, _ in results)
        loser = [e for r, e in results if r != 0]
        thermo = jfcli.read_bytes(os.path.join(d, "thermo.csv")) if os.path.exists(os.path.join(d, "thermo.csv")) else b""
        try:
            summary = json.load(open(os.path.join(d, "summary.json")))
        except (OSError, ValueError):
            summary = None
        ok = (rcs == [0, 2] and b"\0" not in thermo and thermo.count(b"\n") > 10 and summary is not None
              and not os.path.exists(os.path.join(d, ".jamflow.lock"))
              and len([l for l in loser[0].splitlines() if l.strip()]) == 1)
        print(("ok   " if ok else "FAIL ") + f"race {attempt}: rcs {rcs}, the other said {loser[0].strip() if loser else None!r}")
        if not ok:
            problems.append(f"race {attempt}")


if CASE == "run_run":
    case_run(lambda d: ["run", "-o", d, "--force", *jfcli.set_args(jfcli.FAST)])
elif CASE == "run_resume":
    case_run(lambda d: ["run", "-o", d, "--resume"])
elif CASE == "analyze_run":
    case_run(lambda d: ["analyze", d])
elif CASE == "study_run":
    case_study()
elif CASE == "stale":
    case_stale()
elif CASE == "race":
    case_race()
else:
    print(f"unknown case {CASE}")
    sys.exit(1)
print(f"{len(problems)} problem(s): {problems}")
sys.exit(1 if problems else 0)

"""Studies under faults (issue "Reliability", item 2; docs/reliability.md).

  python3 test_study_faults.py JAMFLOW_BIN WORK_DIR CASE [--kills K] [--seed S]

  kills          an uninterrupted `study --jobs 2` A; then study B killed with SIGKILL at random moments (K >= 10
                 kills that landed while it ran, each restart with --resume), and a last --resume to the end: B's
                 summary.csv (without its timing columns) and exponents.json must equal A's
  failing_point  one point of a study cannot run (another process holds its directory's lock): the study reports
                 that point with its reason, the other chain finishes, and the study exits 2 naming it; once the
                 holder lets go, --resume completes the study
Exit 0 pass, 1 fail.
"""

import argparse
import csv
import fcntl
import io
import os
import random
import signal
import subprocess
import sys
import time

import jfcli

ap = argparse.ArgumentParser()
ap.add_argument("bin")
ap.add_argument("work")
ap.add_argument("case")
ap.add_argument("--kills", type=int, default=12)
ap.add_argument("--seed", type=int, default=1)
args = ap.parse_args()
jf = jfcli.Jamflow(args.bin)
problems = []

# Two chains (N = 2000 and 1500), three rates; a few seconds of work per chain on one core.
STUDY = """[run]
dt = 0.02
[output]
thermo_every = 0.01
checkpoint_every = 0.05
snapshot_every = 0
[study]
rates = [1e-1, 1e-2, 3e-3]
sizes = [2000, 1500]
seeds = [1]
first_warmup_strain = 0.2
strains = [0.5, 0.5, 0.5]
warmup_strains = [0.2, 0.2, 0.2]
[study.fss]
bootstrap = 0
"""


def spec_file():
    path = os.path.join(args.work, "faults_study.toml")
    os.makedirs(args.work, exist_ok=True)
    with open(path, "w") as f:
        f.write(STUDY)
    return path


def without_timing(path):
    rows = list(csv.reader(io.StringIO(open(path).read())))
    keep = [i for i, name in enumerate(rows[0]) if not jfcli.TIMING_PATTERN.search(name) and name not in jfcli.TIMING_FIELDS]
    return [[r[i] for i in keep] for r in rows]


def study_cmd(spec, out, *extra):
    return ["study", spec, "-o", out, "--jobs", "2", "--no-figures", "--quiet", *extra]


def case_kills():
    spec = spec_file()
    a = jfcli.remove(os.path.join(args.work, "faults_A"))
    t0 = time.time()
    rc, _, err = jf.run(*study_cmd(spec, a), timeout=600)
    ta = time.time() - t0
    if rc != 0:
        problems.append(f"uninterrupted study: exit {rc}: {err}")
        return
    print(f"uninterrupted study: {ta:.1f} s")
    b = jfcli.remove(os.path.join(args.work, "faults_B"))
    rng = random.Random(args.seed)
    kills, lives = 0, 0
    while kills < args.kills and lives < 4 * args.kills:
        lives += 1
        p = jf.start(*study_cmd(spec, b, *(["--resume"] if os.path.exists(b) else [])))
        delay = rng.uniform(0.05, 0.12 * ta)
        end = time.time() + delay
        while time.time() < end and p.poll() is None:
            time.sleep(0.01)
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()
            kills += 1
        elif p.returncode == 0:
            break  # finished before the kill
        else:
            problems.append(f"life {lives}: exit {p.returncode}: {p.stderr.read()}")
            return
    print(f"{kills} SIGKILLs landed in {lives} starts (delays up to {0.12 * ta:.2f} s)")
    if kills < args.kills:
        problems.append(f"only {kills} kills landed before the study finished (make it longer)")
    rc, _, err = jf.run(*study_cmd(spec, b, "--resume"), timeout=600)
    if rc != 0:
        problems.append(f"final --resume: exit {rc}: {err}")
        return
    same_csv = without_timing(os.path.join(a, "summary.csv")) == without_timing(os.path.join(b, "summary.csv"))
    same_exp = jfcli.read_bytes(os.path.join(a, "exponents.json")) == jfcli.read_bytes(os.path.join(b, "exponents.json"))
    print(("ok   " if same_csv else "FAIL ") + "summary.csv (timing columns aside) equals the uninterrupted study's")
    print(("ok   " if same_exp else "FAIL ") + "exponents.json equals the uninterrupted study's")
    if not (same_csv and same_exp):
        problems.append("results differ after the kills")
    left = [os.path.join(r, f) for r, _, fs in os.walk(b) for f in fs if f.endswith(".tmp")]
    if left:
        problems.append(f"temporary files left: {left}")


def case_failing_point():
    spec = spec_file()
    s = jfcli.remove(os.path.join(args.work, "faults_fail"))
    busy = os.path.join(s, "N1500_seed1", "rate1e-01")
    os.makedirs(busy)
    holder = open(os.path.join(busy, ".jamflow.lock"), "w")
    fcntl.flock(holder, fcntl.LOCK_EX | fcntl.LOCK_NB)  # "another process" writes there (this one)
    rc, out, err = jf.run(*study_cmd(spec, s, "--resume"), timeout=600)
    lines = [l for l in err.splitlines() if l.strip()]
    named = [l for l in lines if "point N1500_seed1/rate1e-01 failed (exit 2)" in l and f"pid {os.getpid()}" in l]
    other_done = os.path.exists(os.path.join(s, "N2000_seed1", "rate3e-03", "summary.json"))
    ok = rc == 2 and named and other_done and os.path.exists(os.path.join(s, "summary.csv"))
    print(("ok   " if ok else "FAIL ") + f"a point that cannot run: exit {rc}, the other chain finished: {other_done}, "
          f"named: {named}")
    if not ok:
        problems.append(f"failing point: rc {rc}, stderr {lines}")
    holder.close()  # the holder lets go
    rc, _, err = jf.run(*study_cmd(spec, s, "--resume"), timeout=600)
    done = all(os.path.exists(os.path.join(s, "N1500_seed1", r, "summary.json")) for r in ("rate1e-01", "rate1e-02", "rate3e-03"))
    print(("ok   " if rc == 0 and done else "FAIL ") + f"--resume after the holder let go: exit {rc}, every point done: {done}")
    if not (rc == 0 and done):
        problems.append(f"resume after the failure: rc {rc}: {err}")


if args.case == "kills":
    case_kills()
elif args.case == "failing_point":
    case_failing_point()
else:
    print(f"unknown case {args.case}")
    sys.exit(1)
print(f"{len(problems)} problem(s): {problems}")
sys.exit(1 if problems else 0)

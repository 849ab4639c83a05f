"""validation/run-validation fails when a limit is missed (issue "Reliability", item 3).

  python3 test_validation_limits.py REPO_DIR WORK_DIR

The measured summaries in validation/results/ are laid out as a finished validation directory (so
run-validation runs nothing: every summary.json exists) and the script must exit 0 on them; then each limit is
broken in turn — S beyond the tolerance, a missing error estimate, a missing T, the energy balance 1 % off, the
profile deviation at 0.03 — and the script must exit 1 and print FAIL. Exit 0 pass, 1 fail.
"""

import copy
import json
import os
import shutil
import subprocess
import sys

REPO, WORK = sys.argv[1], sys.argv[2]
RESULTS = os.path.join(REPO, "validation", "results")
CASES = ["1e-1", "1e-2", "1e-3", "hertz_1e-2", "1e-2_dt0.01"]
problems = []


def lay_out(out, change=None):
    shutil.rmtree(out, ignore_errors=True)
    for code in ("jamflow", "lammps"):
        for c in CASES:
            src = os.path.join(RESULTS, f"{code}_{c}.json")
            if not os.path.exists(src):
                continue
            d = os.path.join(out, f"{code}_{c}")
            os.makedirs(d)
            s = json.load(open(src))
            if change and change[0] == f"{code}_{c}":
                change[1](s)
            json.dump(s, open(os.path.join(d, "summary.json"), "w"))


def run(out):
    # BUILD is never used: every run's summary.json exists, so nothing is simulated.
    p = subprocess.run([os.path.join(REPO, "validation", "run-validation"), "/nonexistent-build", out],
                       capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def expect(name, change, rc_wanted):
    out = os.path.join(WORK, "validation_" + name)
    lay_out(out, change)
    rc, text = run(out)
    ok = rc == rc_wanted and (rc_wanted == 0) == ("FAIL" not in text)
    print(("ok   " if ok else "FAIL ") + f"{name}: exit {rc} (wanted {rc_wanted})")
    if not ok:
        problems.append(name)
        print(text)


def scale(key, f):
    def go(s):
        s[key]["mean"] *= f
    return go


def setv(key, value):
    def go(s):
        s[key] = value
    return go


def null_err(key):
    def go(s):
        s[key]["err"] = None
    return go


os.makedirs(WORK, exist_ok=True)
expect("measured", None, 0)
expect("S_off", ("jamflow_1e-2", scale("S", 1.10)), 1)
expect("no_error_estimate", ("lammps_1e-3", null_err("P")), 1)
expect("T_missing", ("jamflow_hertz_1e-2", lambda s: s.pop("T")), 1)
expect("dt_pair_off", ("jamflow_1e-2_dt0.01", scale("T", 0.85)), 1)
expect("energy_balance", ("jamflow_1e-1", setv("energy_balance", 1.01)), 1)
expect("profile", ("jamflow_1e-3", setv("max_profile_deviation", 0.03)), 1)
print(f"{len(problems)} problem(s)")
sys.exit(1 if problems else 0)

#!/usr/bin/env python3
"""The OpenMP wait setting jamflow gives itself (app/main.cpp).

  python3 test_openmp_env.py JAMFLOW_BIN WORK_DIR
A running `jamflow run` started without GOMP_SPINCOUNT and OMP_WAIT_POLICY has GOMP_SPINCOUNT=1000 in its
environment (/proc/PID/environ: it restarted itself with it, so libgomp read it when it loaded); one started
with GOMP_SPINCOUNT=77 keeps 77, and one with OMP_WAIT_POLICY=active gets no GOMP_SPINCOUNT. Each run still
finishes with exit 0 and the same thermo.csv (the wait setting changes only how threads wait).
"""

import os
import subprocess
import sys

import jfcli
from jfcli import fast, set_args

CFG = fast(output__snapshot_every=0, run__strain=1.0)


def environ_of(pid):
    try:
        with open(f"/proc/{pid}/environ", "rb") as f:
            return dict(e.split(b"=", 1) for e in f.read().split(b"\0") if b"=" in e)
    except OSError:
        return None


def main():
    jf, work, _ = jfcli.main_args()
    work = jfcli.fresh_dir(os.path.join(work, "openmp_env"))
    rep = jfcli.Report("openmp_env")
    base = {k: v for k, v in os.environ.items() if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")}
    cases = (("default", {}, b"1000"), ("user_spin", {"GOMP_SPINCOUNT": "77"}, b"77"),
             ("user_policy", {"OMP_WAIT_POLICY": "active"}, None))
    thermo = {}
    for name, extra, want in cases:
        d = os.path.join(work, name)
        p = subprocess.Popen(jf.cmd("run", "-o", d, *set_args(CFG), "--threads", 2, "--quiet"), env={**base, **extra},
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        seen = {}

        def settled():
            env = environ_of(p.pid)
            if env is None:
                return True
            seen.clear()
            seen.update(env)
            # The restart replaces the environment; before it the variable is absent in every case.
            return want is None or seen.get(b"GOMP_SPINCOUNT") == want

        jfcli.wait_for(settled, 60, interval=0.001)
        got = seen.get(b"GOMP_SPINCOUNT")
        _, err = p.communicate(timeout=300)
        problems = []
        if p.returncode != 0:
            problems.append(f"{jfcli.signal_name(p.returncode)}: {err.strip()[-300:]}")
        if got != want:
            problems.append(f"GOMP_SPINCOUNT in the running process: {got!r}, expected {want!r}")
        thermo[name] = jfcli.read_bytes(os.path.join(d, "thermo.csv")) if p.returncode == 0 else None
        rep.check(name, problems, f"GOMP_SPINCOUNT={got.decode() if got else 'unset'}")
    rep.check("same_results", [] if thermo["default"] and len(set(thermo.values())) == 1
              else ["thermo.csv differs between the wait settings"])
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

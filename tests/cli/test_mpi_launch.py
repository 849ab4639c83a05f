#!/usr/bin/env python3
"""jamflow started by an MPI launcher (app/main.cpp: launchedRanks).

  python3 test_mpi_launch.py JAMFLOW_BIN WORK_DIR
Only `run` and `study` run over several ranks (test_mpi_run.py, test_mpi_study.py); the other commands would
each do the whole work into one directory: with OMPI_COMM_WORLD_SIZE, PMI_SIZE or SLURM_STEP_NUM_TASKS above 1,
`analyze` and `export` exit 2 with one line naming the rank count and create nothing, and so do `run` and
`study` where jamflow was built without MPI (jamflow --version says); with MPI, `run` and `study` find that MPI
connects only this one process of the 4 the variables announce (as under `srun --mpi=none` with another MPI)
and exit 2 with one line saying so. One rank (a launcher with -np 1, or the
variables at 1) runs normally. Where Open MPI's mpirun is installed, `mpirun --oversubscribe -np 2 jamflow
analyze` is refused the same way (one line: rank 0 says it), and `-np 1 jamflow run` runs normally.
"""

import os
import shutil
import subprocess
import sys

import jfcli
from jfcli import fast, set_args

CFG = fast(output__snapshot_every=0, run__strain=0.02, run__warmup_strain=0.0)
STUDY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "default.toml")


def main():
    jf, work, _ = jfcli.main_args()
    work = jfcli.fresh_dir(os.path.join(work, "mpi_launch"))
    rep = jfcli.Report("mpi_launch")
    base = {k: v for k, v in os.environ.items() if k not in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS")}

    def refused(cmd, env, says):
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
        lines = [l for l in r.stderr.splitlines() if l.startswith("jamflow:")]
        problems = []
        if r.returncode != 2:
            problems.append(f"exit {r.returncode}, expected 2")
        if len(lines) != 1:
            problems.append(f"expected one line, stderr {r.stderr.strip()[-300:]!r}")
        if lines and says not in lines[0]:
            problems.append(f"the line does not say {says!r}: {lines[0]!r}")
        return r, problems

    rc, out, err = jf.run("--version")
    with_mpi = "built with MPI" in out + err
    for var in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"):
        d = os.path.join(work, f"env_{var}")
        # With MPI, `run` and `study` start MPI, which connects only this one process: refused as such.
        over_ranks = (("run", "-o", d, *set_args(CFG)), ("study", STUDY, "-o", d + "_study"))
        for command in (*over_ranks, ("analyze", d), ("export", d, "--format", "gsd", "-o", d + "_study.gsd")):
            expect = "started 4 processes but MPI connects 1" if with_mpi and command in over_ranks else "one of 4 MPI ranks"
            env = {**base, var: "4"}
            if with_mpi and command in over_ranks and "ASAN_OPTIONS" in env:  # Open MPI's blocks at MPI_Finalize
                env["ASAN_OPTIONS"] += ":detect_leaks=0"
            _, problems = refused(jf.cmd(*command), env, expect)
            for made in (d, d + "_study", d + "_study.gsd"):
                if os.path.exists(made):
                    problems.append(f"{made} was created")
            rep.check(f"{var}.{command[0]}", problems, "exit 2, one line, nothing written")
    d = os.path.join(work, "one_rank")
    r = subprocess.run(jf.cmd("run", "-o", d, *set_args(CFG), "--quiet"), env={**base, "OMPI_COMM_WORLD_SIZE": "1"},
                       capture_output=True, text=True, timeout=300)
    rep.check("one_rank_env", [] if r.returncode == 0 and os.path.exists(os.path.join(d, "summary.json"))
              else [f"exit {r.returncode}: {r.stderr.strip()[-300:]}"], "runs normally")

    mpirun = shutil.which("mpirun")
    if not mpirun:
        rep.skip("mpirun", "Open MPI's mpirun is not installed")
        return rep.finish()
    launch = [mpirun, "--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])
    d2 = os.path.join(work, "mpirun_np2")
    r = subprocess.run(launch + ["-np", "2"] + [str(a) for a in jf.cmd("analyze", d2)],
                       env=base, capture_output=True, text=True, timeout=120)
    lines = [l for l in r.stderr.splitlines() if l.startswith("jamflow:")]
    problems = [] if r.returncode != 0 else ["mpirun exited 0"]
    if len(lines) != 1 or "one of 2 MPI ranks" not in lines[0]:
        problems.append(f"stderr {r.stderr.strip()[-400:]!r}")
    if os.path.exists(d2):
        problems.append("the directory was created")
    rep.check("mpirun_np2_analyze", problems, f"mpirun exit {r.returncode}, {len(lines)} refusal line(s)")
    d1 = os.path.join(work, "mpirun_np1")
    r = subprocess.run(launch + ["-np", "1"] + [str(a) for a in jf.cmd("run", "-o", d1, *set_args(CFG), "--quiet")],
                       env=base, capture_output=True, text=True, timeout=300)
    rep.check("mpirun_np1", [] if r.returncode == 0 and os.path.exists(os.path.join(d1, "summary.json"))
              else [f"exit {r.returncode}: {r.stderr.strip()[-300:]}"], "one rank runs normally")
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""One state point over MPI ranks: `mpirun -np R jamflow run` (docs/parallel.md).

  python3 test_mpi_run.py JAMFLOW_BIN WORK_DIR
Against the same point run in one process (--threads 1):
- R = 2 (the chosen grid; 1 and 2 threads a rank), R = 3 with --grid 3x1x1 and R = 4, and R = 2 at N = 2600 (more
  particles than the correlators' tracers): exit 0; every frame of trajectory.h5 (positions,
  velocities, images, ...) is the same bits, and so are the correlators' and the snapshot files (hr.csv,
  msd.csv, vacf.csv, sk.csv, the pictures); thermo.csv has the same rows, every value within 1e-12 of its
  column's largest magnitude or one unit of its last printed digit (the contact measures are summed over ranks
  in another order), and summary.json's values within 1e-12 relatively;
- kill -9 of one rank of an R = 3 run, then --resume on 2 ranks: the same comparison (a longer run);
- SIGTERM to an R = 2 run (mpirun passes it on: one "caught signal" line from rank 0, every rank exits 143),
  then --resume in one process: the same comparison;
- the output directory exists (only rank 0 looks): exit 2, one line, nothing changed; --grid that does not
  match R, or more ranks along an axis than cells: exit 2, one line, nothing created.
Skipped where Open MPI's mpirun is not installed or jamflow was built without MPI (jamflow --version).
"""

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import jfcli
from jfcli import fast, set_args

CFG = fast(system__n=1500, run__strain=0.8, output__snapshot_every=0.2, output__checkpoint_every=0.05)
# More particles than the correlators' 2048 tracers: rank 0's mirror then gets only the tracers between the
# state's gathers (DistributedSystem::watchTracers), and the others stay behind.
MANY = fast(system__n=2600, run__strain=0.4, output__snapshot_every=0.2, output__checkpoint_every=0.2,
            output__thermo_every=0.05)  # thermo rows (whole gathers) every 25 steps, correlator samples every 5
# Long enough (3000 rows) that a kill or a signal lands in the middle on a fast machine.
LONG = fast(system__n=1500, run__strain=30, output__snapshot_every=1, output__checkpoint_every=0.05)
RTOL = 1e-12
SAME_BYTES = ("hr.csv", "msd.csv", "vacf.csv", "sk.csv", "snapshot_first.png", "snapshot_last.png")


def compare_thermo(a_path, b_path):
    with open(a_path) as f:
        a = [l.rstrip("\n").split(",") for l in f]
    with open(b_path) as f:
        b = [l.rstrip("\n").split(",") for l in f]
    if a[0] != b[0] or len(a) != len(b):
        return [f"thermo.csv: {len(a) - 1} vs {len(b) - 1} rows or other columns"], 0
    problems, differing = [], 0
    for j, name in enumerate(a[0]):
        col = [abs(float(r[j])) for r in a[1:] if not math.isnan(float(r[j]))]
        scale = max(col, default=0.0)
        for i in range(1, len(a)):
            x, y = a[i][j], b[i][j]
            if x == y:
                continue
            differing += 1
            fx, fy = float(x), float(y)
            tol = max(RTOL * scale, jfcli.printed_unit(x), jfcli.printed_unit(y))
            if math.isnan(fx) or math.isnan(fy) or abs(fx - fy) > tol:
                problems.append(f"thermo.csv row {i} {name}: {x} vs {y}")
    return problems[:5], differing


def compare_values(a, b, path, problems):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if jfcli.TIMING_PATTERN.search(k) or k in jfcli.TIMING_FIELDS:
                continue
            if k not in a or k not in b:
                problems.append(f"summary.json: {path}{k} only on one side")
            else:
                compare_values(a[k], b[k], f"{path}{k}.", problems)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            compare_values(x, y, f"{path}[{i}].", problems)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not (a == b or (math.isnan(a) and math.isnan(b)) or abs(a - b) <= RTOL * max(abs(a), abs(b))):
            problems.append(f"summary.json: {path[:-1]}: {a!r} vs {b!r}")
    elif a != b:
        problems.append(f"summary.json: {path[:-1]}: {a!r} vs {b!r}")


def compare_trajectories(a_path, b_path):
    import h5py
    import numpy as np
    problems, datasets = [], 0
    with h5py.File(a_path, "r") as fa, h5py.File(b_path, "r") as fb:
        names = []
        fa["particles"].visit(lambda n: names.append(n) if isinstance(fa["particles"][n], h5py.Dataset) else None)
        for n in names:
            if n not in fb["particles"]:
                problems.append(f"trajectory.h5: particles/{n} missing")
                continue
            x, y = np.asarray(fa["particles"][n]), np.asarray(fb["particles"][n])
            datasets += 1
            if x.shape != y.shape or x.tobytes() != y.tobytes():
                problems.append(f"trajectory.h5: particles/{n} differs")
    return problems, datasets


def compare_to_single(ref, got):
    problems, differing = compare_thermo(os.path.join(ref, "thermo.csv"), os.path.join(got, "thermo.csv"))
    for name in SAME_BYTES:
        pa, pb = os.path.join(ref, name), os.path.join(got, name)
        if os.path.exists(pa) != os.path.exists(pb) or (os.path.exists(pa) and jfcli.read_bytes(pa) != jfcli.read_bytes(pb)):
            problems.append(f"{name} differs")
    with open(os.path.join(ref, "summary.json")) as f:
        sa = json.load(f)
    with open(os.path.join(got, "summary.json")) as f:
        sb = json.load(f)
    compare_values(sa, sb, "", problems)
    traj_problems, datasets = compare_trajectories(os.path.join(ref, "trajectory.h5"), os.path.join(got, "trajectory.h5"))
    problems += traj_problems
    return problems, f"{datasets} trajectory datasets the same bits, {differing} thermo values differ in their last digits"


def main():
    jf, work, _ = jfcli.main_args()
    work = jfcli.fresh_dir(os.path.join(work, "mpi_run"))
    rep = jfcli.Report("mpi_run")
    mpirun = shutil.which("mpirun")
    rc, out, err = jf.run("--version")
    if not mpirun or "built with MPI" not in out + err:
        rep.skip("all", "no mpirun, or jamflow built without MPI")
        return rep.finish()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMI_", "SLURM_"))}
    env["OMP_NUM_THREADS"] = "1"
    # Under the sanitizer build: Open MPI 4.1 leaves blocks allocated at MPI_Finalize (tests/mpi/CMakeLists.txt);
    # the leak check stays on for the runs in one process.
    mpi_env = dict(env)
    if "ASAN_OPTIONS" in mpi_env:
        mpi_env["ASAN_OPTIONS"] += ":detect_leaks=0"
    launch = [mpirun, "--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])
    args = set_args(CFG)

    def mpi(ranks, *cmd, **kw):
        return subprocess.run(launch + ["-np", str(ranks)] + [str(a) for a in jf.cmd(*cmd)], env=mpi_env,
                              capture_output=True, text=True, timeout=kw.get("timeout", 300))

    ref = os.path.join(work, "single")
    r = subprocess.run(jf.cmd("run", "-o", ref, *args, "--threads", "1", "--quiet"), env=env, capture_output=True,
                       text=True, timeout=300)
    if r.returncode != 0:
        rep.fail("single", r.stderr[-400:])
        return rep.finish()

    for ranks, threads, extra in ((2, 1, []), (2, 2, []), (3, 1, ["--grid", "3x1x1"]), (4, 1, [])):
        d = os.path.join(work, f"ranks{ranks}_threads{threads}")
        r = mpi(ranks, "run", "-o", d, *args, "--threads", str(threads), *extra)
        if r.returncode != 0:
            rep.fail(f"ranks{ranks}", f"exit {r.returncode}: {r.stderr[-400:]}")
            continue
        lines = [l for l in r.stderr.splitlines() if l.startswith("jamflow: done")]
        problems, detail = compare_to_single(ref, d)
        if len(lines) != 1:
            problems.append(f"expected one 'done' line (rank 0 prints), got {len(lines)}")
        rep.check(f"ranks{ranks}_threads{threads}{'_' + extra[1] if extra else ''}", problems, detail)

    many_ref, many = os.path.join(work, "single_many"), os.path.join(work, "ranks2_many")
    r = subprocess.run(jf.cmd("run", "-o", many_ref, *set_args(MANY), "--threads", "1", "--quiet"), env=env,
                       capture_output=True, text=True, timeout=300)
    r2 = mpi(2, "run", "-o", many, *set_args(MANY), "--threads", "1", "--quiet")
    if r.returncode != 0 or r2.returncode != 0:
        rep.fail("ranks2_more_than_the_tracers", f"exit {r.returncode} / {r2.returncode}: {(r.stderr + r2.stderr)[-400:]}")
    else:
        problems, detail = compare_to_single(many_ref, many)
        rep.check("ranks2_more_than_the_tracers", problems, f"N = 2600: {detail}")

    long_ref = os.path.join(work, "single_long")
    long_args = set_args(LONG)
    r = subprocess.run(jf.cmd("run", "-o", long_ref, *long_args, "--threads", "1", "--quiet"), env=env,
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        rep.fail("single_long", r.stderr[-400:])
        return rep.finish()

    def resumed(r, where, d, problems):  # a finished --resume, compared with the long reference
        if r.returncode != 0:
            problems.append(f"--resume {where}: exit {r.returncode}: {r.stderr[-300:]}")
            return ""
        more, detail = compare_to_single(long_ref, d)
        problems += more
        return detail

    # kill -9 of one rank at R = 3 once a checkpoint past the start exists, then --resume on 2 ranks.
    d = os.path.join(work, "killed")
    p = subprocess.Popen(launch + ["-np", "3"] + [str(a) for a in jf.cmd("run", "-o", d, *long_args, "--threads",
                         "1", "--quiet")], env=mpi_env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def rows():
        try:
            with open(os.path.join(d, "thermo.csv")) as f:
                return sum(1 for _ in f)
        except OSError:
            return 0
    jfcli.wait_for(lambda: rows() > 300, 120)
    ranks_pids = [int(x) for x in subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True,
                                                 text=True).stdout.split()]
    killed = False
    if ranks_pids and p.poll() is None:
        os.kill(ranks_pids[-1], signal.SIGKILL)
        killed = True
    p.wait(timeout=120)
    p.stderr.read()
    problems = [] if killed else ["the run ended before a rank could be killed"]
    if os.path.exists(os.path.join(d, "summary.json")):
        problems.append("the killed run finished")
    detail = resumed(mpi(2, "run", "-o", d, "--resume", "--threads", "1", "--quiet"), "on 2 ranks", d, problems)
    rep.check("kill9_rank_then_resume_on_2", problems, f"mpirun exit {p.returncode}; {detail}")

    # SIGTERM to an R = 2 run (mpirun forwards it), then --resume in one process.
    d = os.path.join(work, "term")
    p = subprocess.Popen(launch + ["-np", "2"] + [str(a) for a in jf.cmd("run", "-o", d, *long_args, "--threads",
                         "1")], env=mpi_env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    jfcli.wait_for(lambda: os.path.exists(os.path.join(d, "checkpoint.bin")) and os.path.exists(
        os.path.join(d, "thermo.csv")) and sum(1 for _ in open(os.path.join(d, "thermo.csv"))) > 300, 120)
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=120)
    err_text = p.stderr.read()
    problems = []
    if os.path.exists(os.path.join(d, "summary.json")):
        problems.append("the interrupted run finished (SIGTERM came too late)")
    detail = resumed(subprocess.run(jf.cmd("run", "-o", d, "--resume", "--threads", "1", "--quiet"), env=env,
                                    capture_output=True, text=True, timeout=300), "in one process", d, problems)
    caught = [l for l in err_text.splitlines() if "caught signal" in l]
    # (Each rank exits 143; what mpirun itself returns after forwarding a signal is Open MPI's choice.)
    if len(caught) != 1 or p.returncode == 0:
        problems.append(f"expected a failing exit and one 'caught signal' line: exit {p.returncode}, "
                        f"{err_text[-300:]!r}")
    rep.check("sigterm_then_resume_alone", problems, f"mpirun exit {p.returncode}, {len(caught)} 'caught signal' "
              f"line(s); {detail}")

    # Rank 0 alone finds the directory taken: every rank stops (exit 2), one line, the directory untouched.
    problems, line = jfcli.one_error_line(mpi(2, "run", "-o", ref, *args, "--threads", "1"), "exists")
    again, _ = compare_to_single(ref, ref)
    rep.check("existing_directory", problems + again, line)

    # A grid finer than the cells (found from the config, before anything is written; 3 cells per side at
    # N = 100), and a grid that does not match the ranks: nothing created.
    for name, ranks, extra, says in (("grid_finer_than_cells", 4, ["--grid", "1x1x4", "--set", "system.n=100"], "--grid 1x1x4"),
                                     ("bad_grid", 2, ["--grid", "3x1x1"], "3x1x1")):
        d = os.path.join(work, name)
        problems, line = jfcli.one_error_line(mpi(ranks, "run", "-o", d, *args, *extra), says)
        if os.path.exists(d):
            problems.append("the run directory was created")
        rep.check(name, problems, line)
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

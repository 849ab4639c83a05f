#!/usr/bin/env python3
"""A study over MPI ranks: `mpirun -np R jamflow study … --ranks-per-point K` (docs/parallel.md).

  python3 test_mpi_study.py JAMFLOW_BIN WORK_DIR
Against the same study run in one process (--jobs 1 --threads 1), 4 chains (N = 400, 600 x seeds 1, 2) of two
rates each:
- R = 2, K = 1 (two chains at once, each point in one process): exit 0; every point's thermo.csv and the
  correlator files byte-identical, trajectory.h5 the same bits; summary.csv the same text but for its timing
  columns; exponents.json byte-identical;
- R = 4, K = 2 (two groups of two ranks): exit 0; trajectory.h5 and the correlator files the same bits,
  thermo.csv within 1e-12 of each column's largest magnitude (the contact measures are summed over ranks in
  another order, test_mpi_run.py), summary.csv's values within 1e-12 relatively, exponents.json's too;
- SIGTERM to every rank of an R = 4, K = 2 study once a point has finished: mpirun fails, one "interrupted" line (rank 0 says
  it); then --resume with R = 2, K = 1: the comparison above against a longer study run in one process;
- kill -9 of one rank of an R = 2 study, then --resume in one process: the same comparison;
- --dry-run under R = 4, K = 2: exit 0, the plan printed once, nothing created;
- K that does not divide R, --jobs 2 under mpirun, a point too small to split over K ranks, an existing
  directory: exit 2, one line, nothing created or changed; --ranks-per-point 2 without mpirun: exit 2, one line.
Skipped where Open MPI's mpirun is not installed or jamflow was built without MPI (jamflow --version).
"""

import csv
import glob
import json
import math
import os
import shutil
import signal
import subprocess
import sys

import jfcli
from test_mpi_run import compare_thermo, compare_trajectories, compare_values

SAME_BYTES = ("hr.csv", "msd.csv", "vacf.csv", "sk.csv")
RTOL = 1e-12


def spec_text(strain):
    return ("[run]\ndt = 0.02\n[output]\nthermo_every = 0.01\ncheckpoint_every = 0.05\nsnapshot_every = 0.1\n"
            "[study]\nrates = [1e-1, 5e-2]\nsizes = [400, 600]\nseeds = [1, 2]\nfirst_warmup_strain = 0.05\n"
            f"strains = {strain}\nwarmup_strains = 0.05\n")


def point_dirs(study):
    return sorted(os.path.relpath(os.path.dirname(p), study)
                  for p in glob.glob(os.path.join(study, "N*", "rate*", "config.toml")))


def compare_studies(ref, got, bitwise):
    """Problems of `got` against the single-process study `ref`, and a one-line detail."""
    problems, differing = [], 0
    points = point_dirs(ref)
    if point_dirs(got) != points:
        return [f"point directories {point_dirs(got)} vs {points}"], ""
    for p in points:
        a, b = os.path.join(ref, p), os.path.join(got, p)
        if bitwise:
            if jfcli.read_bytes(os.path.join(a, "thermo.csv")) != jfcli.read_bytes(os.path.join(b, "thermo.csv")):
                problems.append(f"{p}/thermo.csv differs")
        else:
            more, n = compare_thermo(os.path.join(a, "thermo.csv"), os.path.join(b, "thermo.csv"))
            problems += [f"{p}: {m}" for m in more]
            differing += n
        for name in SAME_BYTES:
            if jfcli.read_bytes(os.path.join(a, name)) != jfcli.read_bytes(os.path.join(b, name)):
                problems.append(f"{p}/{name} differs")
        more, _ = compare_trajectories(os.path.join(a, "trajectory.h5"), os.path.join(b, "trajectory.h5"))
        problems += [f"{p}: {m}" for m in more]
    with open(os.path.join(ref, "summary.csv")) as f:
        ra = list(csv.DictReader(f))
    with open(os.path.join(got, "summary.csv")) as f:
        rb = list(csv.DictReader(f))
    if len(ra) != len(rb) or len(ra) != len(points):
        problems.append(f"summary.csv: {len(rb)} rows vs {len(ra)}, {len(points)} points")
    for x, y in zip(ra, rb):
        row = f"N {x.get('N')} rate {x.get('rate')} seed {x.get('seed')}"
        for k in x:
            if jfcli.TIMING_PATTERN.search(k) or k in jfcli.TIMING_FIELDS or x[k] == y.get(k):
                continue
            try:
                fx, fy = float(x[k]), float(y[k])
            except (TypeError, ValueError):
                problems.append(f"summary.csv {row} {k}: {x[k]!r} vs {y.get(k)!r}")
                continue
            if bitwise or not (abs(fx - fy) <= RTOL * max(abs(fx), abs(fy)) or (math.isnan(fx) and math.isnan(fy))):
                problems.append(f"summary.csv {row} {k}: {x[k]} vs {y[k]}")
    ea, eb = os.path.join(ref, "exponents.json"), os.path.join(got, "exponents.json")
    if bitwise:
        if jfcli.read_bytes(ea) != jfcli.read_bytes(eb):
            problems.append("exponents.json differs")
    else:
        with open(ea) as f, open(eb) as g:
            compare_values(json.load(f), json.load(g), "exponents.json:", problems)
    return problems[:6], (f"{len(points)} points: trajectories and correlators the same bits, "
                          + ("thermo.csv, summary.csv and exponents.json the same" if bitwise else
                             f"{differing} thermo values differ in their last digits, summary and exponents within 1e-12"))


def main():
    jf, work, _ = jfcli.main_args()
    work = jfcli.fresh_dir(os.path.join(work, "mpi_study"))
    rep = jfcli.Report("mpi_study")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMI_", "SLURM_"))}
    env["OMP_NUM_THREADS"] = "1"

    short, long_ = os.path.join(work, "short.toml"), os.path.join(work, "long.toml")
    with open(short, "w") as f:
        f.write(spec_text(0.4))
    with open(long_, "w") as f:
        f.write(spec_text(8))

    def alone(*args):
        return subprocess.run(jf.cmd("study", *args), env=env, capture_output=True, text=True, timeout=600)

    r = alone(short, "-o", os.path.join(work, "x"), "--ranks-per-point", "2")
    problems, line = jfcli.one_error_line(r, "mpirun")
    if os.path.exists(os.path.join(work, "x")):
        problems.append("the study directory was created")
    rep.check("ranks_per_point_without_mpirun", problems, line)

    mpirun = shutil.which("mpirun")
    rc, out, err = jf.run("--version")
    if not mpirun or "built with MPI" not in out + err:
        rep.skip("mpirun", "no mpirun, or jamflow built without MPI")
        return rep.finish()
    mpi_env = dict(env)
    if "ASAN_OPTIONS" in mpi_env:  # Open MPI's blocks at MPI_Finalize (tests/mpi/CMakeLists.txt)
        mpi_env["ASAN_OPTIONS"] += ":detect_leaks=0"
    launch = [mpirun, "--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])

    def mpi_cmd(ranks, *args):
        return launch + ["-np", str(ranks)] + jf.cmd("study", *args)

    def mpi(ranks, *args):
        return subprocess.run(mpi_cmd(ranks, *args), env=mpi_env, capture_output=True, text=True, timeout=600)

    refs = {}
    for name, spec in (("short", short), ("long", long_)):
        refs[name] = os.path.join(work, f"single_{name}")
        r = alone(spec, "-o", refs[name], "--jobs", "1", "--threads", "1", "--no-figures", "--quiet")
        if r.returncode != 0:
            rep.fail(f"single_{name}", f"exit {r.returncode}: {r.stderr[-400:]}")
            return rep.finish()

    for ranks, k in ((2, 1), (4, 2)):
        d = os.path.join(work, f"ranks{ranks}_k{k}")
        r = mpi(ranks, short, "-o", d, "--ranks-per-point", str(k), "--no-figures")
        if r.returncode != 0:
            rep.fail(f"ranks{ranks}_k{k}", f"exit {r.returncode}: {r.stderr[-400:]}")
            continue
        problems, detail = compare_studies(refs["short"], d, bitwise=k == 1)
        heads = [l for l in r.stderr.splitlines() if l.startswith("jamflow study: 8 points in 4 chains")]
        if len(heads) != 1 or f"{ranks // k} groups of {k} MPI rank" not in heads[0]:
            problems.append(f"expected one line naming {ranks // k} groups of {k}: {heads}")
        # The groups share the chains: 4 points each (both chains of a size go to different groups).
        for g in range(ranks // k):
            done = [l for l in r.stderr.splitlines() if f"/4 of group {g}]" in l and ": done in" in l]
            if len(done) != 4:
                problems.append(f"group {g} finished {len(done)} points, expected 4")
        rep.check(f"ranks{ranks}_k{k}", problems, detail)

    def resume_and_compare(r, where, d, problems):  # a finished --resume against the long reference: its detail
        if r.returncode != 0:
            problems.append(f"--resume {where}: exit {r.returncode}: {r.stderr[-300:]}")
            return ""
        more, detail = compare_studies(refs["long"], d, bitwise=False)
        problems += more
        return detail

    def finished_points(d):
        return len(glob.glob(os.path.join(d, "N*", "rate*", "summary.json")))

    def started_second(d):  # a point has finished and a later one has a checkpoint
        return finished_points(d) >= 1 and any(
            not os.path.exists(os.path.join(os.path.dirname(c), "summary.json"))
            for c in glob.glob(os.path.join(d, "N*", "rate*", "checkpoint.bin")))

    # SIGTERM to every rank of an R = 4, K = 2 study, then --resume with R = 2, K = 2: the partial points
    # continue over two ranks from checkpoints written by another group.
    d = os.path.join(work, "term")
    p = subprocess.Popen(mpi_cmd(4, long_, "-o", d, "--ranks-per-point", "2", "--no-figures"), env=mpi_env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    jfcli.wait_for(lambda: started_second(d) or p.poll() is not None, 300, interval=0.01)
    # SIGTERM to every rank, as Slurm's scancel sends it (mpirun, signalled itself, would SIGKILL the ranks 1 s
    # after forwarding it: too soon for a sanitizer build to end the study).
    for pid in subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True, text=True).stdout.split():
        os.kill(int(pid), signal.SIGTERM)
    p.wait(timeout=300)
    err_text = p.stderr.read()
    problems = []
    interrupted = [l for l in err_text.splitlines() if "jamflow study: interrupted" in l]
    if p.returncode == 0 or len(interrupted) != 1 or "--resume" not in interrupted[0]:
        problems.append(f"expected a failing exit and one 'interrupted' line: exit {p.returncode}, {err_text[-300:]!r}")
    if os.path.exists(os.path.join(d, "summary.csv")):
        problems.append("the interrupted study finished")
    before = finished_points(d)
    detail = resume_and_compare(mpi(2, long_, "-o", d, "--resume", "--ranks-per-point", "2", "--no-figures", "--quiet"),
                       "on 2 ranks, one group", d, problems)
    rep.check("sigterm_then_resume_on_one_group_of_2", problems, f"mpirun exit {p.returncode}, {before} of 8 points "
              f"finished before; {detail}")

    # kill -9 of one rank of an R = 2, K = 1 study, then --resume in one process.
    d = os.path.join(work, "killed")
    p = subprocess.Popen(mpi_cmd(2, long_, "-o", d, "--no-figures", "--quiet"), env=mpi_env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    jfcli.wait_for(lambda: started_second(d) or p.poll() is not None, 300, interval=0.01)
    ranks_pids = [int(x) for x in subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True,
                                                 text=True).stdout.split()]
    killed = bool(ranks_pids) and p.poll() is None
    if killed:
        os.kill(ranks_pids[-1], signal.SIGKILL)
    p.wait(timeout=300)
    p.stderr.read()
    problems = [] if killed else ["the study ended before a rank could be killed"]
    before = finished_points(d)
    detail = resume_and_compare(alone(long_, "-o", d, "--resume", "--jobs", "1", "--threads", "1", "--no-figures", "--quiet"),
                       "in one process", d, problems)
    rep.check("kill9_rank_then_resume_alone", problems, f"mpirun exit {p.returncode}, {before} of 8 points "
              f"finished before; {detail}")

    d = os.path.join(work, "dry")
    r = mpi(4, short, "-o", d, "--ranks-per-point", "2", "--dry-run", "--speed", "20")
    totals = [l for l in r.stdout.splitlines() if l.startswith("total:")]
    problems = [] if r.returncode == 0 else [f"exit {r.returncode}: {r.stderr[-300:]}"]
    if len(totals) != 1 or "2 groups of 2 MPI ranks" not in totals[0]:
        problems.append(f"expected the plan once, for 2 groups of 2 ranks: {r.stdout[-400:]!r}")
    if os.path.exists(d):
        problems.append("the dry run created the directory")
    rep.check("dry_run", problems, totals[0] if totals else "")

    for name, ranks, extra, says in (("k_does_not_divide_r", 3, ["--ranks-per-point", "2"], "does not divide the 3 MPI ranks"),
                                     ("jobs_under_mpirun", 2, ["--jobs", "2"], "--jobs 2"),
                                     # N = 400 has 5 list cells per side: 7 ranks (prime) cannot split it
                                     ("point_too_small_for_k", 7, ["--ranks-per-point", "7"],
                                      "cannot run on --ranks-per-point 7")):
        d = os.path.join(work, name)
        problems, line = jfcli.one_error_line(mpi(ranks, short, "-o", d, *extra), says)
        if os.path.exists(d):
            problems.append("the study directory was created")
        rep.check(name, problems, line)

    d = os.path.join(work, "ranks2_k1")
    before = {p: jfcli.read_bytes(p) for p in glob.glob(os.path.join(d, "**", "*.csv"), recursive=True)}
    problems, line = jfcli.one_error_line(mpi(2, short, "-o", d, "--no-figures"), "exists")
    after = {p: jfcli.read_bytes(p) for p in glob.glob(os.path.join(d, "**", "*.csv"), recursive=True)}
    if before != after:
        problems.append("the existing study changed")
    rep.check("existing_directory", problems, line)
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

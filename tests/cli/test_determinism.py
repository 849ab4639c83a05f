#!/usr/bin/env python3
"""Determinism (issue 6, part 5).

  python3 test_determinism.py JAMFLOW_BIN WORK_DIR
Runs the same config and seed twice with --threads 1 and twice with --threads 2 and asserts
  * the same thread count gives a bit-identical thermo.csv (and identical result files and summary.json apart
    from timings),
  * 1 and 2 threads give a bit-identical thermo.csv too (the design: full neighbour list, each particle sums its
    own forces in list order, reductions in a fixed order),
  * without --threads (the measured choice, thread_probe.hpp: on 2 or more cores the run steps windows on 1
    and 2 threads and changes between them mid-run), thermo.csv is bit-identical to --threads 1, and the
    summary's step_seconds_by_threads shows both counts,
  * a different seed gives a different thermo.csv (the comparison is not vacuous).
"""

import json
import os
import sys

import jfcli
from jfcli import fast, set_args

CFG = fast(output__snapshot_every=0.1)


def main():
    jf, work, _ = jfcli.main_args()
    work = jfcli.fresh_dir(os.path.join(work, "determinism"))
    rep = jfcli.Report("determinism")
    dirs = {}
    for label, threads, seed in (("t1a", 1, 1), ("t1b", 1, 1), ("t2a", 2, 1), ("t2b", 2, 1), ("seed2", 1, 2)):
        d = os.path.join(work, label)
        rc, _, err = jf.run("run", "-o", d, *set_args(CFG), "--set", f"system.seed={seed}", "--threads", threads,
                            "--quiet", timeout=300)
        if rc != 0:
            rep.fail(f"run {label}", f"{jfcli.signal_name(rc)}: {err.strip()}")
            return rep.finish()
        dirs[label] = d
    rep.check("same seed, --threads 1 twice: identical", jfcli.compare_runs(dirs["t1a"], dirs["t1b"]))
    rep.check("same seed, --threads 2 twice: identical", jfcli.compare_runs(dirs["t2a"], dirs["t2b"]))
    rep.check("same seed, --threads 1 vs 2: identical", jfcli.compare_runs(dirs["t1a"], dirs["t2a"]))
    # Long enough (4000 steps at N = 2000) for the probe's windows on 1 and 2 threads.
    cores = len(os.sched_getaffinity(0))  # what OpenMP's omp_get_num_procs() counts
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    long_cfg = set_args(fast(system__n=2000, run__strain=7.8, output__snapshot_every=1, output__checkpoint_every=1))
    got = {}
    for label, extra in (("long_t1", ["--threads", "1"]), ("measured", [])):
        d = os.path.join(work, label)
        rc, _, err = jf.run("run", "-o", d, *long_cfg, "--quiet", *extra, timeout=300, env=env)
        if rc != 0:
            rep.fail(f"run {label}", f"{jfcli.signal_name(rc)}: {err.strip()[-300:]}")
            return rep.finish()
        got[label] = d
    problems = jfcli.compare_runs(got["long_t1"], got["measured"])
    with open(os.path.join(got["measured"], "summary.json")) as f:
        used = json.load(f)["step_seconds_by_threads"]
    if cores >= 2 and not {"1", "2"} <= set(used):
        problems.append(f"on {cores} cores the run did not step on both 1 and 2 threads: {used}")
    rep.check(f"threads measured ({cores} cores; stepping seconds by thread count {used}): identical to "
              "--threads 1", problems)
    same = jfcli.read_bytes(os.path.join(dirs["t1a"], "thermo.csv")) == jfcli.read_bytes(
        os.path.join(dirs["seed2"], "thermo.csv"))
    rep.check("another seed: thermo.csv differs", ["seeds 1 and 2 gave the same thermo.csv"] if same else [])
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

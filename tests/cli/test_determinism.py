#!/usr/bin/env python3
"""Determinism (issue 6, part 5).

  python3 test_determinism.py JAMFLOW_BIN WORK_DIR
Runs the same config and seed twice with --threads 1 and twice with --threads 2 and asserts
  * the same thread count gives a bit-identical thermo.csv (and identical result files and summary.json apart
    from timings),
  * 1 and 2 threads give a bit-identical thermo.csv too (the design: full neighbour list, each particle sums its
    own forces in list order, reductions in a fixed order),
  * a different seed gives a different thermo.csv (the comparison is not vacuous).
"""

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
    same = jfcli.read_bytes(os.path.join(dirs["t1a"], "thermo.csv")) == jfcli.read_bytes(
        os.path.join(dirs["seed2"], "thermo.csv"))
    rep.check("another seed: thermo.csv differs", ["seeds 1 and 2 gave the same thermo.csv"] if same else [])
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

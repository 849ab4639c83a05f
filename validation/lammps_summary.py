#!/usr/bin/python3
"""Summarise the measured run of validation/lammps_shear.in.

Parses log.lammps, keeps ONLY the thermo block of the measured `run` (the one
after the JAMFLOW_MEASURE_BEGIN marker), and reports mean and standard error
of
    S = -Pxy
    P = (Pxx + Pyy + Pzz)/3            (kinetic, fluctuation velocities, + contact)
    T = <|v_i - v_stream|^2>           = T_lammps * (3N-3)/N   (M = 1)
    z = mean contacts per particle     (compute contact/atom, all particles)
plus steps_per_second of the measured run from its "Loop time" line.

Error bars: Flyvbjerg-Petersen blocking (J. Chem. Phys. 91, 461 (1989)).
The series is repeatedly halved by averaging neighbouring pairs (an odd last
sample is dropped); at each level with n blocks the naive standard error is
sqrt(var/(n-1)).  Once blocks are longer than the correlation time this
estimate plateaus.  We report the MAXIMUM over all levels that still have at
least MIN_BLOCKS (=8) blocks: conservative, needs no plateau fit, and the
8-block floor keeps the relative uncertainty of the error itself at
<= 1/sqrt(2*7) ~ 27%.  The per-level table is stored in summary.json under
"blocking" for inspection.  If the series is too short to reach a plateau the
error is underestimated; use a longer `--strain`.
"""
import argparse
import json
import re
import sys

import numpy as np

MIN_BLOCKS = 8


def blocking(x, min_blocks=MIN_BLOCKS):
    """Return (mean, err, levels); levels = list of (nblocks, se, se_of_se)."""
    x = np.asarray(x, dtype=float)
    mean = float(x.mean()) if x.size else float("nan")
    levels = []
    y = x.copy()
    while y.size >= min_blocks:
        n = y.size
        se = float(np.sqrt(y.var(ddof=0) / (n - 1)))
        levels.append((n, se, se / np.sqrt(2.0 * (n - 1))))
        if n % 2:
            y = y[:-1]
        y = 0.5 * (y[0::2] + y[1::2])
    if levels:
        err = max(l[1] for l in levels)
    elif x.size > 1:  # too short for blocking: naive SE (underestimate)
        err = float(x.std(ddof=1) / np.sqrt(x.size))
    else:
        err = float("nan")
    return mean, err, levels


def parse_log(path):
    """Return (header, rows ndarray, loop_seconds, loop_steps, natoms, params)."""
    with open(path) as f:
        lines = f.read().splitlines()
    params = {}
    for ln in lines:
        if ln.startswith("JAMFLOW_PARAMS"):
            for kv in ln.split()[1:]:
                k, v = kv.split("=")
                params[k] = float(v) if re.match(r"^[-+0-9.eE]+$", v) else v
    try:
        start = next(i for i, ln in enumerate(lines) if ln.strip() == "JAMFLOW_MEASURE_BEGIN")
    except StopIteration:
        sys.exit(f"{path}: no JAMFLOW_MEASURE_BEGIN marker (run incomplete?)")
    header, rows, loop = None, [], None
    for ln in lines[start + 1:]:
        s = ln.split()
        if header is None:
            if s and s[0] == "Step":
                header = s
            continue
        if ln.startswith("Loop time"):
            loop = ln
            break
        if len(s) == len(header):
            try:
                rows.append([float(t) for t in s])
            except ValueError:
                pass  # e.g. a WARNING line with the same word count
    if header is None or loop is None:
        sys.exit(f"{path}: measured thermo block incomplete")
    m = re.match(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", loop)
    loop_s, nprocs, nsteps, natoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    return header, np.array(rows), loop_s, nsteps, natoms, nprocs, params


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("-o", "--out", help="write summary.json here (default: stdout only)")
    ap.add_argument("--wall-seconds", type=float, default=None, help="total wall time of the lmp process")
    a = ap.parse_args()

    header, rows, loop_s, nsteps, N, nprocs, params = parse_log(a.log)
    col = {h: i for i, h in enumerate(header)}
    # first row = state at the end of warmup (step 0 of the measured run): drop it,
    # leaving exactly nmeas/nevery equally spaced samples inside the window
    rows = rows[1:]
    pxx, pyy, pzz, pxy = (rows[:, col[f"c_myP[{k}]"]] for k in (1, 2, 3, 4))
    series = {
        "S": -pxy,
        "P": (pxx + pyy + pzz) / 3.0,
        "T": rows[:, col["c_myTemp"]] * (3.0 * N - 3.0) / N,
        "z": rows[:, col["v_zmean"]],
    }
    out = {}
    blk = {}
    for k, x in series.items():
        mean, err, levels = blocking(x)
        out[k] = {"mean": mean, "err": err}
        blk[k] = [{"nblocks": n, "se": se, "se_err": see} for n, se, see in levels]
    out["steps"] = nsteps
    out["wall_seconds"] = a.wall_seconds
    out["steps_per_second"] = nsteps / loop_s if loop_s > 0 else None
    out["measured_loop_seconds"] = loop_s
    out["n_samples"] = int(rows.shape[0])
    out["N"] = N
    out["nprocs"] = nprocs
    out["params"] = params
    # diagnostic: contact-only (virial) part of S, and kinetic part of S from temp/deform
    V = params.get("L", float("nan")) ** 3
    if "c_pvir[4]" in col:
        out["diag"] = {
            "S_contact_mean": float(-rows[:, col["c_pvir[4]"]].mean()),
            "S_kinetic_mean_from_ke_tensor": float(-rows[:, col["c_myTemp[4]"]].mean() / V),
            "S_total_minus_contact_mean": float((-pxy + rows[:, col["c_pvir[4]"]]).mean()),
        }
    out["blocking"] = blk
    txt = json.dumps(out, indent=2)
    if a.out:
        with open(a.out, "w") as f:
            f.write(txt + "\n")
    short = {k: out[k] for k in ("S", "P", "T", "z", "steps", "wall_seconds", "steps_per_second")}
    print(json.dumps(short, indent=2))


if __name__ == "__main__":
    main()

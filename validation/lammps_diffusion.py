#!/usr/bin/python3
"""D_y, D_z from the msd.txt of `run_lammps.sh --msd` (lammps_shear.in with -var msd 1).

msd.txt is LAMMPS `fix ave/time` output of `compute msd all msd com yes`, defined right
before the measured run (origin = its first step), columns: step msd_x msd_y msd_z msd.
Under `fix deform xy ... remap v` the unwrapped y and z carry no affine drift, so msd_y and
msd_z are the non-affine MSDs (jamflow's msd_y, msd_z); msd_x is NOT (it holds the streaming).

Method (single time origin, all N particles):
  * D_a = slope/2 of an ordinary least-squares line msd_a(t) = c + s t over the last half of
    the measured window, t in [T/2, T] (t >> tau ~ 10-20 is needed).
  * err: the fit window is split into 4 equal sub-windows, a line is fitted in each, and
    err = std(sub-slopes, ddof=1)/sqrt(4)/2.  The relative uncertainty of that error is
    itself ~ 1/sqrt(2*3) ~ 40 %.
Multiple time origins (from msd_traj.txt = unwrapped y, z of all atoms every nevery steps,
if present): per-frame centre of mass removed (as `com yes`), MSD_a(lag) averaged over all
origins, lags up to T/2; D_a = OLS slope/2 over lags in [T/8, T/2] (jamflow: [5 tau, T/2]).
err: jackknife over 8 equal time blocks, each (origin, later-time) pair assigned to the block
of its later time (jamflow's scheme); blocks are correlated over the fitted lags (> block
length), so this error is a lower bound.  Written as D_y_multiorigin, D_z_multiorigin.
Independent seeds are the real check of both errors.

Writes D_y, D_z {"mean","err"} (plus "msd_fit" details) into --summary (merged into an
existing summary.json) or prints them.
"""
import argparse
import json
import os
import sys

import numpy as np

NSUB = 4


def read_msd(path):
    rows = []
    with open(path) as f:
        for ln in f:
            if ln.startswith("#") or not ln.strip():
                continue
            rows.append([float(t) for t in ln.split()])
    a = np.array(rows)
    if a.ndim != 2 or a.shape[1] < 4:
        sys.exit(f"{path}: unexpected format")
    return a


def log_params(log):
    with open(log) as f:
        for ln in f:
            if ln.startswith("JAMFLOW_MSD"):
                return {k: float(v) for k, v in (kv.split("=") for kv in ln.split()[1:])}
    sys.exit(f"{log}: no JAMFLOW_MSD line (run without -var msd 1?)")


def slope(t, y):
    return float(np.polyfit(t, y, 1)[0])


def fit(t, y):
    T = t[-1]
    w = t >= 0.5 * T
    tf, yf = t[w], y[w]
    if tf.size < 2 * NSUB:
        return None
    s = slope(tf, yf)
    edges = np.linspace(tf[0], tf[-1], NSUB + 1)
    subs = []
    for k in range(NSUB):
        m = (tf >= edges[k]) & (tf <= edges[k + 1])
        subs.append(slope(tf[m], yf[m]))
    err = float(np.std(subs, ddof=1) / np.sqrt(NSUB))
    return {"mean": 0.5 * s, "err": 0.5 * err}, {"t_lo": float(tf[0]), "t_hi": float(tf[-1]),
                                                  "n_points": int(tf.size),
                                                  "sub_window_D": [0.5 * x for x in subs]}


def read_traj(path):
    """Return array (frames, N, 2) of unwrapped (y, z), atoms sorted by id, and the steps."""
    frames, steps = [], []
    with open(path) as f:
        while True:
            ln = f.readline()
            if not ln:
                break
            if ln.startswith("ITEM: TIMESTEP"):
                steps.append(int(f.readline()))
            elif ln.startswith("ITEM: NUMBER OF ATOMS"):
                n = int(f.readline())
            elif ln.startswith("ITEM: ATOMS"):
                cols = ln.split()[2:]
                a = np.loadtxt([f.readline() for _ in range(n)])
                a = a[np.argsort(a[:, cols.index("id")])]
                frames.append(a[:, [cols.index("yu"), cols.index("zu")]])
    return np.array(frames), np.array(steps)


def multiorigin(Y, t, nblk=8, lo_frac=0.125):
    """Y: (F, N) one component.  Returns ({"mean","err"}, info)."""
    Y = Y - Y.mean(axis=1, keepdims=True)  # centre of mass removed
    F = Y.shape[0]
    T = t[-1] - t[0]
    kmax = (F - 1) // 2
    dt = (t[-1] - t[0]) / (F - 1)
    blk = np.minimum((np.arange(F) * nblk) // F, nblk - 1)  # block of each frame (later time)
    sums = np.zeros((kmax + 1, nblk))
    cnts = np.zeros((kmax + 1, nblk))
    for k in range(1, kmax + 1):
        d2 = ((Y[k:] - Y[:-k]) ** 2).mean(axis=1)
        sums[k] = np.bincount(blk[k:], weights=d2, minlength=nblk)
        cnts[k] = np.bincount(blk[k:], minlength=nblk)
    lag = np.arange(kmax + 1) * dt
    w = (lag >= lo_frac * T) & (lag > 0)

    def est(s, c):
        return 0.5 * slope(lag[w], s[w] / c[w])

    full = est(sums.sum(1), cnts.sum(1))
    jk = np.array([est(sums.sum(1) - sums[:, b], cnts.sum(1) - cnts[:, b]) for b in range(nblk)])
    err = float(np.sqrt((nblk - 1) / nblk * ((jk - jk.mean()) ** 2).sum()))
    msd = sums.sum(1)[1:] / cnts.sum(1)[1:]
    return {"mean": full, "err": err}, {"lag_lo": float(lag[w][0]), "lag_hi": float(lag[w][-1]),
                                        "n_lags": int(w.sum()), "jackknife_blocks": nblk,
                                        "msd_at_lag_hi": float(msd[-1])}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("msd", help="msd.txt")
    ap.add_argument("--log", required=True, help="log.lammps of the same run (for step0, dt)")
    ap.add_argument("--summary", help="summary.json to update (created if missing)")
    a = ap.parse_args()

    p = log_params(a.log)
    d = read_msd(a.msd)
    t = (d[:, 0] - p["step0"]) * p["dt"]
    keep = t >= 0
    t, d = t[keep], d[keep]
    if t[0] > 0:  # origin sample missing from the file: msd(0) = 0 by construction
        t = np.concatenate([[0.0], t])
        d = np.vstack([np.zeros(d.shape[1]), d])
    out, info = {}, {"method": "OLS slope/2 over t in [T/2,T], single origin at start of measured run; "
                               f"err = std of {NSUB} sub-window slopes/sqrt({NSUB})/2",
                     "T": float(t[-1]), "n_samples": int(t.size)}
    for key, c in (("D_y", 2), ("D_z", 3)):
        r = fit(t, d[:, c])
        out[key] = r[0] if r else None
        info[key] = r[1] if r else None
    out["msd_fit"] = info
    traj = os.path.join(os.path.dirname(os.path.abspath(a.msd)), "msd_traj.txt")
    if os.path.exists(traj):
        X, steps = read_traj(traj)
        keep = steps >= p["step0"]
        X, tt = X[keep], (steps[keep] - p["step0"]) * p["dt"]
        minfo = {"method": "multiple origins, COM removed, OLS slope/2 over lags [T/8, T/2]; err = "
                           "jackknife over 8 time blocks (pair -> block of later time), a lower bound",
                 "frames": int(tt.size)}
        for key, c in (("D_y", 0), ("D_z", 1)):
            r = multiorigin(X[:, :, c], tt)
            out[key + "_multiorigin"] = r[0]
            minfo[key] = r[1]
        out["msd_multiorigin_fit"] = minfo
    if a.summary:
        s = json.load(open(a.summary)) if os.path.exists(a.summary) else {}
        s.update(out)
        with open(a.summary, "w") as f:
            f.write(json.dumps(s, indent=2) + "\n")
    print(json.dumps({k: out[k] for k in ("D_y", "D_z", "D_y_multiorigin", "D_z_multiorigin") if k in out},
                     indent=2))


if __name__ == "__main__":
    main()

"""trajectory.h5 is H5MD 1.1 that standard readers open correctly (issue "Ecosystem", item 1).

  python3 test_h5md.py JAMFLOW_BIN WORK_DIR

A short sheared run (N = 500, γ̇ = 0.1, a frame every 0.1 strain) is written, then:
  spec     every attribute and shape H5MD 1.1 requires (h5py): h5md version/author/creator, the units module,
           box dimension (scalar) / boundary / edges, step and time of every element hard-linked to position's
           (the spec requires it of box), units as scalar variable-length ASCII strings, the parameters group
           equal to config.toml, ESPResSo's Lees-Edwards record, the velocity convention stated
  sheared  box/edges is the sheared cell: rows (L,0,0), (Δ',L,0), (0,0,L), Δ' the offset folded into (−L/2, L/2]
  mdanalysis  Debian's MDAnalysis loads it (frames, positions, times, box), and its distance search with that box
           finds exactly the contacts of a brute-force Lees-Edwards search, whose number equals jamflow's own
           contact count z N / 2 in thermo.csv at that step; the plain cube (the old box) finds other pairs, so the
           check can fail
Exit 0 pass, 1 fail.
"""

import math
import os
import shutil
import subprocess
import sys
import warnings

import h5py
import numpy as np

BIN, WORK = sys.argv[1], sys.argv[2]
N = 500
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def run_dir():
    d = os.path.join(WORK, "h5md_run")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(WORK, exist_ok=True)
    args = [BIN, "run", "-o", d, "--quiet", "--threads", "1"]
    for k, v in {"system.n": N, "system.seed": 3, "shear.rate": 0.1, "run.warmup_strain": 0.2, "run.strain": 0.6,
                 "output.snapshot_every": 0.1, "output.thermo_every": 0.01}.items():
        args += ["--set", f"{k}={v}"]
    subprocess.run(args, check=True)
    return d


def is_vlen_ascii_scalar(obj, name):
    a = obj.attrs.get_id(name)
    t = a.get_type()
    return (a.shape == () and isinstance(t, h5py.h5t.TypeStringID) and t.is_variable_str()
            and t.get_cset() == h5py.h5t.CSET_ASCII)


def is_fixed_string_scalar(obj, name):
    a = obj.attrs.get_id(name)
    t = a.get_type()
    return a.shape == () and isinstance(t, h5py.h5t.TypeStringID) and not t.is_variable_str()


def same_object(a, b):
    return h5py.h5o.get_info(a.id).token == h5py.h5o.get_info(b.id).token if hasattr(h5py.h5o.get_info(a.id), "token") \
        else h5py.h5o.get_info(a.id).addr == h5py.h5o.get_info(b.id).addr


def folded(offset, L):
    t = offset / L
    t -= math.floor(t + 0.5)
    if t <= -0.5:
        t += 1.0
    return t * L


def le_contacts(pos, radius, L, offset):
    """Brute-force contacts (i < j, r < R_i + R_j) under the sliding-brick minimum image (box.hpp's rule)."""
    out = {}
    for i in range(len(pos) - 1):
        d = pos[i] - pos[i + 1:]
        up, down = d[:, 1] > 0.5 * L, d[:, 1] < -0.5 * L
        d[up, 1] -= L
        d[up, 0] -= offset
        d[down, 1] += L
        d[down, 0] += offset
        d[:, 0] -= L * np.rint(d[:, 0] / L)
        d[:, 2] -= L * np.rint(d[:, 2] / L)
        r = np.sqrt((d * d).sum(axis=1))
        for k in np.nonzero(r < radius[i] + radius[i + 1:])[0]:
            out[(i, i + 1 + int(k))] = float(r[k])
    return out


def main():
    d = run_dir()
    path = os.path.join(d, "trajectory.h5")
    f = h5py.File(path, "r")

    # --- spec ---
    h = f["h5md"]
    check(list(h.attrs["version"]) == [1, 1] and h.attrs["version"].dtype.kind == "i", "h5md version is Integer[2] = 1.1")
    check(is_fixed_string_scalar(h["author"], "name"), "h5md/author name: fixed-length scalar string")
    check(all(is_fixed_string_scalar(h["creator"], k) for k in ("name", "version")), "h5md/creator name and version")
    units = h["modules/units"]
    check(list(units.attrs["version"]) == [1, 0] and is_vlen_ascii_scalar(units, "system"),
          "modules/units: version [1,0], system a variable-length string")
    check(list(h["modules/lees_edwards"].attrs["version"]) == [1, 0], "modules/lees_edwards has a version")
    box = f["particles/all/box"]
    dim = box.attrs.get_id("dimension")
    check(dim.shape == () and box.attrs["dimension"] == 3 and np.asarray(box.attrs["dimension"]).dtype.kind == "i",
          "box dimension: scalar Integer = 3")
    check([b.decode() for b in box.attrs["boundary"]] == ["periodic"] * 3, "box boundary: 3 x periodic")
    pos_el = f["particles/all/position"]
    frames = pos_el["value"].shape[0]
    check(pos_el["value"].shape == (frames, N, 3) and frames >= 6, f"position value [{frames}][{N}][3]")
    steps, times = pos_el["step"][()], pos_el["time"][()]
    check(pos_el["step"].dtype.kind == "i" and np.all(np.diff(steps) > 0), "step: Integer, increasing")
    check(pos_el["time"].dtype.kind == "f" and np.all(np.diff(times) > 0), "time: Float, increasing")
    elements = ["particles/all/box/edges", "particles/all/velocity", "particles/all/box_crossings",
                "particles/all/nonaffine_displacement", "particles/all/lees_edwards/offset",
                "particles/all/lees_edwards/direction", "particles/all/lees_edwards/normal",
                "observables/lees_edwards_offset", "observables/strain", "observables/shear_rate"]
    for e in elements:
        g = f[e]
        check(g["value"].shape[0] == frames and same_object(g["step"], pos_el["step"])
              and same_object(g["time"], pos_el["time"]), f"{e}: {frames} frames, step and time hard-linked")
    check("image" not in f["particles/all"], "no 'image' element (the crossing counts are not H5MD's image)")
    check(all(not isinstance(f["observables"][k], h5py.Group) or "value" in f["observables"][k]
              for k in f["observables"]), "observables: every member is an element (no nested groups)")
    for name in ["particles/all/box/edges/value", "particles/all/nonaffine_displacement/value",
                 "particles/all/radius", "particles/all/lees_edwards/offset/value",
                 "observables/lees_edwards_offset/value", "observables/shear_rate/value"]:
        check("unit" in f[name].attrs and is_vlen_ascii_scalar(f[name], "unit"),
              f"{name}: unit '{f[name].attrs.get('unit')}' (scalar VL ASCII)")
    vdesc = f["particles/all/velocity/value"].attrs["description"].decode()
    check("fluctuation" in vdesc and "shear_rate*(y - L/2)" in vdesc, "velocity convention stated in the file")
    par = f["parameters"]
    toml = open(os.path.join(d, "config.toml")).read()
    check(par.attrs["config_toml"].decode() == toml, "parameters/config_toml equals config.toml")
    check(par["system"].attrs["n"] == N and par["shear"].attrs["rate"] == 0.1
          and par["system"].attrs["n"].dtype.kind == "i" and par["contact"].attrs["law"] == b"hooke",
          "parameters: typed attributes per key (system.n, shear.rate, contact.law)")

    # --- sheared box ---
    L = float(f["particles/all/box/edges/value"][0, 0, 0])
    offsets = f["observables/lees_edwards_offset/value"][()]
    edges = f["particles/all/box/edges/value"][()]
    expect = np.array([[[L, 0, 0], [folded(o, L), L, 0], [0, 0, L]] for o in offsets])
    check(np.array_equal(edges, expect), "box/edges rows (L,0,0), (offset folded, L, 0), (0,0,L) in every frame")
    check(np.array_equal(f["particles/all/lees_edwards/offset/value"][:, 0], offsets)
          and np.all(f["particles/all/lees_edwards/direction/value"][()] == 0)
          and np.all(f["particles/all/lees_edwards/normal/value"][()] == 1),
          "ESPResSo record: lees_edwards offset = the observable, direction 0 (x), normal 1 (y)")

    # --- MDAnalysis ---
    warnings.simplefilter("ignore")
    import MDAnalysis as mda
    from MDAnalysis.lib.distances import self_capped_distance
    u = mda.Universe(path, format="H5MD", topology_format="MINIMAL", n_atoms=N, convert_units=False)
    check(u.atoms.n_atoms == N and u.trajectory.n_frames == frames, f"MDAnalysis {mda.__version__}: {N} atoms, {frames} frames")
    frame = int(np.argmax(np.abs(edges[:, 1, 0])))  # the most sheared cell
    u.trajectory[frame]
    pos64 = f["particles/all/position/value"][frame]
    check(np.array_equal(u.atoms.positions, pos64.astype(np.float32)), f"frame {frame}: positions equal the file's")
    check(abs(u.trajectory.ts.time - times[frame]) < 1e-6 * times[frame], f"frame {frame}: time {u.trajectory.ts.time}")
    tilt = edges[frame, 1, 0]
    lx, ly, gamma = u.dimensions[0], u.dimensions[1], u.dimensions[5]
    check(abs(lx - L) < 1e-4 and abs(ly - math.hypot(L, tilt)) < 1e-4
          and abs(gamma - math.degrees(math.atan2(L, tilt))) < 1e-3,
          f"MDAnalysis box {np.round(u.dimensions, 4).tolist()} is the sheared cell (tilt {tilt:.4f})")

    radius = f["particles/all/radius"][()]
    offset = float(offsets[frame])
    truth = le_contacts(pos64.copy(), radius, L, offset)
    z_row = None
    with open(os.path.join(d, "thermo.csv")) as t:
        head = t.readline().strip().split(",")
        for line in t:
            row = line.strip().split(",")
            if int(row[head.index("step")]) == int(steps[frame]):
                z_row = float(row[head.index("z")])
    check(z_row is not None and abs(z_row * N / 2 - len(truth)) < 1e-6,
          f"brute-force Lees-Edwards contacts {len(truth)} = jamflow's z N / 2 = {None if z_row is None else z_row * N / 2}")
    margin = 1e-4  # float32 positions: pairs this close to contact may fall either side
    sure = {p for p, r in truth.items() if r < 1.0 - margin}

    def mda_pairs(box):
        pairs, dist = self_capped_distance(u.atoms.positions, 1.0, box=box)
        return {(int(min(a, b)), int(max(a, b))): float(r) for (a, b), r in zip(pairs, dist) if r < 1.0}

    found = mda_pairs(u.dimensions)
    found_sure = {p for p, r in found.items() if r < 1.0 - margin}
    borderline = {p for p, r in truth.items() if r >= 1.0 - margin}
    check(found_sure - borderline == sure and set(found) - borderline - sure == set(),
          f"MDAnalysis distance search in the sheared cell: {len(found)} contacts, the brute force's {len(truth)}")
    cube = mda_pairs(np.array([L, L, L, 90.0, 90.0, 90.0], dtype=np.float32))
    check(set(cube) != set(truth), f"the plain cube finds other pairs ({len(set(cube) ^ set(truth))} differ): the check can fail")

    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""`jamflow export` and `jamflow run --from FILE` (docs/interchange.md) against the programs that read the files.

  python3 test_export.py JAMFLOW_BIN WORK_DIR PROBE_BIN CASE
CASE:
  fixture     WORK/export/{mono,bi}: short sheared runs (N = 1000 mono, N = 600 bi, rate 0.1, 3 frames each)
  formats     every format: GSD through gsd.hoomd (schema, box, N, types, positions, diameters, velocities to
              float32 precision; minimum-image distances of contacting pairs = jamflow's), LAMMPS dump and
              extended XYZ parsed; --frame, default names, no overwrite without --force, no temporary files left
  lammps      LAMMPS (`lmp`) reads the data file; its first-step per-atom forces, pressure tensor (kinetic with
              compute temp/deform + virial) and virial equal the engine's on the imported state
              (PROBE_BIN: the same import as run --from) within 1e-10; read_dump of the exported dump gives the
              same forces; and the comparison is sharp: a flipped tilt, fluctuation instead of lab velocities,
              and `run 0` (whose ghost atoms get no velocity jump) each miss by far more
  roundtrip   run --from FILE (data, GSD, a GSD written by gsd.hoomd itself, --frame): the first thermo row
              equals the source run's row at that frame (positions-only columns exactly for the data file)
  bad_input   each bad input: exit 2, one error line naming the problem, nothing written
Exit 0 pass, 1 fail, 77 skipped (lmp or python3-gsd missing).
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys

import jfcli

RATE = 0.1
RUNS = {
    "mono": {"system.n": "1000", "system.dispersity": "mono"},
    "bi": {"system.n": "600", "system.dispersity": "bi"},
}
COMMON = {"shear.rate": str(RATE), "run.warmup_strain": "0.2", "run.strain": "0.4", "output.snapshot_every": "0.2",
          "output.checkpoint_every": "0"}
FRAMES = 3  # steps 100, 200, 300
POSITION_COLUMNS = ("S_el", "P_el", "E_el", "z", "S_kin", "P_kin", "T")

LAMMPS_IN = """units lj
dimension 3
boundary p p p
atom_style sphere
comm_modify vel yes
read_data ${data}
${dump_line}
pair_style gran/hooke 1.0 0.0 4.0 0.0 0.0 0
pair_coeff * *
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
timestep 0.02
fix integ all nve
fix def all deform 1 xy erate ${rate} remap v
compute myTemp all temp/deform
compute myP all pressure myTemp
compute pvir all pressure NULL virial
thermo_style custom step c_myP[1] c_myP[2] c_myP[3] c_myP[4] c_myP[5] c_myP[6] &
  c_pvir[1] c_pvir[2] c_pvir[3] c_pvir[4] c_pvir[5] c_pvir[6]
thermo_modify norm no format float %.17g
thermo 1
dump f all custom 1 ${forces} id fx fy fz
dump_modify f sort id format float %.17g
run ${nsteps}
"""


def fixture_dir(work):
    return os.path.join(work, "export")


def run_dir(work, name):
    return os.path.join(fixture_dir(work), name)


def build_fixture(jf, work):
    final = fixture_dir(work)
    tmp = final + f".tmp{os.getpid()}"
    jfcli.fresh_dir(tmp)
    for name, keys in RUNS.items():
        rc, _, err = jf.run("run", "-o", os.path.join(tmp, name), *jfcli.set_args({**keys, **COMMON}), "--threads", "1",
                            "--quiet", timeout=300)
        if rc != 0:
            raise RuntimeError(f"fixture run {name} failed ({jfcli.signal_name(rc)}): {err.strip()}")
    if os.path.exists(final):
        shutil.rmtree(final)
    os.rename(tmp, final)


def thermo_rows(path):
    with open(path) as f:
        lines = f.read().splitlines()
    head = lines[0].split(",")
    return [dict(zip(head, l.split(","))) for l in lines[1:]]


def read_data(path):
    """LAMMPS data file as written by jamflow export: L, xy, {id: (d, x, y, z)}, {id: (vx, vy, vz)}, title."""
    with open(path) as f:
        lines = f.read().splitlines()
    out = {"title": lines[0], "atoms": {}, "vel": {}}
    sec = None
    for l in lines[1:]:
        t = l.split("#")[0].strip()
        if not t:
            continue
        if t in ("Atoms", "Velocities"):
            sec = t
            continue
        f = t.split()
        if sec is None:
            if f[-2:] == ["xlo", "xhi"]:
                out["L"] = float(f[1]) - float(f[0])
            if f[-3:] == ["xy", "xz", "yz"]:
                out["xy"], out["xz"], out["yz"] = map(float, f[:3])
        elif sec == "Atoms":
            out["atoms"][int(f[0])] = (float(f[2]), float(f[4]), float(f[5]), float(f[6]))
        else:
            out["vel"][int(f[0])] = (float(f[1]), float(f[2]), float(f[3]))
    return out


def lattice_residual(d, L, xy):
    """A difference vector brought to its nearest lattice image (lattice (L,0,0), (xy,L,0), (0,0,L)); returns the
    residual and the y image count."""
    dx, dy, dz = d
    ny = round(dy / L)
    dy -= ny * L
    dx -= ny * xy
    dx -= round(dx / L) * L
    dz -= round(dz / L) * L
    return (dx, dy, dz), ny


def have_gsd():
    try:
        import gsd.hoomd  # noqa: F401
        return True
    except ImportError:
        return False


class Case:
    def __init__(self, jf, work, probe, name):
        self.jf, self.work, self.probe = jf, work, probe
        self.dir = jfcli.fresh_dir(os.path.join(work, "export_cases", name))
        self.report = jfcli.Report(f"cli.export.{name}")

    def path(self, *p):
        return os.path.join(self.dir, *p)

    def export(self, run, fmt, *extra):
        rc, out, err = self.jf.run("export", run, "--format", fmt, "--quiet", *extra)
        if rc != 0:
            raise RuntimeError(f"export {fmt} failed ({jfcli.signal_name(rc)}): {err.strip()}")

    def probe_json(self, file, *extra):
        p = subprocess.run([self.probe, file, "--rate", str(RATE), *extra], capture_output=True, text=True, timeout=120)
        if p.returncode != 0:
            raise RuntimeError(f"probe failed on {file}: {p.stderr.strip()}")
        return json.loads(p.stdout)


# ---------------------------------------------------------------- formats
def case_formats(c):
    import numpy as np
    import gsd.fl
    import gsd.hoomd

    rep = c.report
    for name in RUNS:
        src = run_dir(c.work, name)
        run = c.path(name)
        jfcli.copy_run(src, run)
        for fmt in ("gsd", "lammps-data", "lammps-dump", "xyz"):
            c.export(run, fmt)
        c.export(run, "lammps-data", "--frame", "0")
        c.export(run, "gsd", "--frame", "1", "-o", c.path(f"{name}-1.gsd"))
        c.export(run, "lammps-data", "--frame", "1", "-o", c.path(f"{name}-1.data"))
        last = FRAMES - 1
        names = {f"frame_{last}{e}" for e in (".gsd", ".data", ".dump", ".xyz")} | {"frame_0.data"}
        missing = sorted(n for n in names if not os.path.exists(os.path.join(run, n)))
        rep.check(f"{name}.default_names", [f"missing {m}" for m in missing], f"{sorted(names)}")
        leftovers = [f for f in os.listdir(run) + os.listdir(c.dir) if ".tmp" in f]
        rep.check(f"{name}.no_temporary_files", [f"left {f}" for f in leftovers])

        for frame, data_path, gsd_path in ((last, os.path.join(run, f"frame_{last}.data"),
                                            os.path.join(run, f"frame_{last}.gsd")),
                                           (1, c.path(f"{name}-1.data"), c.path(f"{name}-1.gsd"))):
            data = read_data(data_path)
            L, xy = data["L"], data["xy"]
            ids = sorted(data["atoms"])
            problems = []
            with gsd.fl.open(gsd_path, "rb") as fl:
                if fl.schema != "hoomd" or tuple(fl.schema_version) != (1, 4) or tuple(fl.gsd_version) != (2, 0):
                    problems.append(f"schema {fl.schema} {fl.schema_version}, file version {fl.gsd_version}")
            traj = gsd.hoomd.open(gsd_path, "rb")
            if len(traj) != 1:
                problems.append(f"{len(traj)} frames")
            snap = traj[0]
            box = [float(v) for v in snap.configuration.box]
            f32 = float(np.float32(L))
            if box[:3] != [f32] * 3 or box[4:] != [0.0, 0.0] or abs(box[3] - xy / L) > 1e-7:
                problems.append(f"box {box} vs L = {L}, xy/L = {xy / L}")
            if not -0.5 <= box[3] <= 0.5:
                problems.append(f"tilt factor {box[3]} outside [-1/2, 1/2]")
            if snap.configuration.dimensions != 3 or snap.particles.N != len(ids):
                problems.append(f"dimensions {snap.configuration.dimensions}, N {snap.particles.N} vs {len(ids)}")
            want_types = ["A"] if name == "mono" else ["A", "B"]
            if list(snap.particles.types) != want_types:
                problems.append(f"types {snap.particles.types}")
            rate = float(snap.log["jamflow/shear_rate"][0])
            if rate != RATE:
                problems.append(f"log/jamflow/shear_rate {rate}")
            pos = snap.particles.position.astype(float)
            vel = snap.particles.velocity.astype(float)
            diam = snap.particles.diameter.astype(float)
            tid = snap.particles.typeid
            worst_p = worst_v = 0.0
            for k, i in enumerate(ids):
                d, x, y, z = data["atoms"][i]
                vx, vy, vz = data["vel"][i]
                if diam[k] != float(np.float32(d)) or want_types[tid[k]] != ("A" if d == 1.0 else "B"):
                    problems.append(f"particle {i}: diameter {diam[k]} type {tid[k]} vs d = {d}")
                    break
                # GSD = data - L/2, up to a lattice vector; the y image changes the lab vx by rate * L.
                res, ny = lattice_residual((pos[k][0] - (x - L / 2), pos[k][1] - (y - L / 2), pos[k][2] - (z - L / 2)),
                                           L, xy)
                worst_p = max(worst_p, max(abs(r) for r in res))
                # data vx = v + rate y (LAMMPS streaming from ylo = 0); GSD vx = v + rate y_hoomd (centred box)
                dv = (vel[k][0] - (vx - RATE * L / 2 + ny * RATE * L), vel[k][1] - vy, vel[k][2] - vz)
                worst_v = max(worst_v, max(abs(v) for v in dv))
                lo = box[3] * pos[k][1] - L / 2
                if not (-L / 2 <= pos[k][1] < L / 2 and -L / 2 <= pos[k][2] < L / 2
                        and lo - 1e-5 <= pos[k][0] < lo + L + 1e-5):
                    problems.append(f"particle {i}: GSD position {pos[k]} outside the tilted box")
                    break
            if worst_p > 4e-7 * L:
                problems.append(f"positions differ by {worst_p:.3g} (float32 of L: {6e-8 * L:.3g})")
            if worst_v > 1e-6 * max(1.0, RATE * L):
                problems.append(f"velocities differ by {worst_v:.3g}")
            rep.check(f"{name}.gsd_frame{frame}", problems,
                      f"N = {len(ids)}, box {box}, max position difference {worst_p:.2e}, velocity {worst_v:.2e}")

            # Minimum-image distances of contacting pairs: HOOMD's rule on the GSD file = jamflow's on its state.
            pr = c.probe_json(data_path)
            lx, ly, lz, t = box[0], box[1], box[2], box[3]
            worst = worst_flip = 0.0
            for (a, b, r) in pr["contacts"]:
                d = pos[a] - pos[b]
                for sign in (1.0, -1.0):
                    dx, dy, dz = d
                    iz = round(dz / lz)
                    dz -= lz * iz
                    iy = round(dy / ly)
                    dy -= ly * iy
                    dx -= sign * t * ly * iy
                    dx -= lx * round(dx / lx)
                    miss = abs(math.sqrt(dx * dx + dy * dy + dz * dz) - r)
                    if sign > 0:
                        worst = max(worst, miss)
                    else:
                        worst_flip = max(worst_flip, miss)
            problems = []
            if not pr["contacts"]:
                problems.append("no contacts")
            if worst > 1e-6 * L:
                problems.append(f"GSD minimum-image distance differs by {worst:.3g}")
            if worst_flip < 1e-2:
                problems.append(f"a flipped tilt would go unnoticed ({worst_flip:.3g})")
            rep.check(f"{name}.gsd_contact_distances_frame{frame}", problems,
                      f"{len(pr['contacts'])} contacts: max |r_gsd - r_jamflow| = {worst:.2e} (flipped tilt: "
                      f"{worst_flip:.3g})")

        # LAMMPS dump and extended XYZ of the last frame: the same particles, inside the tilted cell.
        data = read_data(os.path.join(run, f"frame_{last}.data"))
        L, xy = data["L"], data["xy"]
        with open(os.path.join(run, f"frame_{last}.dump")) as f:
            dump = f.read().splitlines()
        problems = []
        if dump[0] != "ITEM: TIMESTEP" or dump[4] != "ITEM: BOX BOUNDS xy xz yz pp pp pp":
            problems.append(f"header {dump[:5]}")
        b = [list(map(float, dump[k].split())) for k in (5, 6, 7)]
        if b[0] != [min(0.0, xy), L + max(0.0, xy), xy] or b[1] != [0.0, L, 0.0] or b[2] != [0.0, L, 0.0]:
            problems.append(f"box bounds {b}")
        if dump[8] != "ITEM: ATOMS id type diameter x y z vx vy vz" or int(dump[3]) != len(data["atoms"]):
            problems.append(f"atoms header {dump[8]!r}, count {dump[3]}")
        for row in dump[9:]:
            f = row.split()
            i = int(f[0])
            d, x, y, z = data["atoms"][i]
            vx = data["vel"][i][0]
            xd, yd, zd, vxd = float(f[3]), float(f[4]), float(f[5]), float(f[6])
            if yd != y or zd != z or float(f[2]) != d or vxd != vx or abs(((xd - x) / L) - round((xd - x) / L)) > 1e-12:
                problems.append(f"atom {i}: {row} vs data {data['atoms'][i]}")
                break
            if not xy * y / L - 1e-9 <= xd < L + xy * y / L + 1e-9:
                problems.append(f"atom {i}: x = {xd} outside the tilted cell at y = {y}")
                break
        rep.check(f"{name}.lammps_dump", problems, f"{len(dump) - 9} atoms, bounds {b[0]}")

        with open(os.path.join(run, f"frame_{last}.xyz")) as f:
            xyz = f.read().splitlines()
        problems = []
        info = xyz[1]
        lat = re.search(r'Lattice="([^"]*)"', info)
        vec = list(map(float, lat.group(1).split())) if lat else []
        if vec != [L, 0, 0, xy, L, 0, 0, 0, L]:
            problems.append(f"Lattice {vec}")
        if "Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3" not in info or int(xyz[0]) != len(data["atoms"]):
            problems.append(f"comment line {info[:200]}")
        for k, row in enumerate(xyz[2:]):
            f = row.split()
            d, x, y, z = data["atoms"][k + 1]
            vx = data["vel"][k + 1][0]
            shift = (float(f[1]) - x) / L  # a whole number of box lengths
            if float(f[2]) != y or float(f[3]) != z or float(f[4]) != d / 2 or \
                    abs(float(f[5]) - (vx - RATE * L / 2)) > 1e-12 or abs(shift - round(shift)) > 1e-12:
                problems.append(f"row {k}: {row}")
                break
        rep.check(f"{name}.extended_xyz", problems, f"{len(xyz) - 2} atoms, Lattice {vec[:5]}...")

    # No overwrite without --force; --force replaces.
    run = c.path("mono")
    target = os.path.join(run, f"frame_{FRAMES - 1}.data")
    before = jfcli.read_bytes(target)
    jfcli.write_bytes(target, b"precious")
    rc, _, err = c.jf.run("export", run, "--format", "lammps-data")
    lines = [l for l in err.splitlines() if l.strip()]
    problems = []
    if rc != 2 or len(lines) != 1 or "exists" not in err or jfcli.read_bytes(target) != b"precious":
        problems.append(f"exit {rc}, stderr {lines}, file kept: {jfcli.read_bytes(target) == b'precious'}")
    rc, _, err = c.jf.run("export", run, "--format", "lammps-data", "--force", "--quiet")
    if rc != 0 or jfcli.read_bytes(target) != before:
        problems.append(f"--force: exit {rc}, {err.strip()}")
    rep.check("no_overwrite_without_force", problems)


# ---------------------------------------------------------------- LAMMPS
def lammps(c, data, forces, nsteps=1, dump=None, step=0):
    script = c.path("forces.in")
    with open(script, "w") as f:
        f.write(LAMMPS_IN.replace("${dump_line}", f"read_dump {dump} {step} x y z vx vy vz box yes replace yes"
                                  if dump else ""))
    log = forces + ".log"
    p = subprocess.run(["lmp", "-in", script, "-var", "data", data, "-var", "rate", repr(RATE), "-var", "nsteps",
                        str(nsteps), "-var", "forces", forces, "-nocite", "-screen", "none", "-log", log],
                       capture_output=True, text=True, timeout=300, cwd=c.dir)
    if p.returncode != 0:
        with open(log) as f:
            raise RuntimeError(f"lmp failed: {f.read()[-2000:]}")
    with open(log) as f:
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.split()[:1] == ["Step"])
    vals = list(map(float, lines[k + 1].split()))
    with open(forces) as f:
        text = f.read()
    rows = text.split("ITEM: ATOMS id fx fy fz\n")[1].split("ITEM:")[0].splitlines()
    fr = [list(map(float, r.split()))[1:] for r in rows if r.strip()]
    return {"pressure": vals[1:7], "virial": vals[7:13], "forces": fr}


def compare_forces(lmp_f, jf_f):
    """Largest per-atom |F_lammps - F_jamflow| / max(|F_jamflow|, 1e-3 max|F|), and the atoms beyond 1e-10."""
    fmax = max(math.sqrt(sum(v * v for v in f)) for f in jf_f)
    worst, bad = 0.0, []
    for i, (a, b) in enumerate(zip(lmp_f, jf_f)):
        diff = math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))
        rel = diff / max(math.sqrt(sum(v * v for v in b)), 1e-3 * fmax)
        worst = max(worst, rel)
        if rel > 1e-10:
            bad.append(i)
    return worst, bad


def tensor_rel(a, b):
    return max(abs(x - y) for x, y in zip(a, b)) / max(abs(x) for x in b)


def case_lammps(c):
    rep = c.report
    if shutil.which("lmp") is None:
        rep.skip("lammps", "lmp (Debian package lammps) is not installed")
        return
    for name in RUNS:
        run = c.path(name)
        jfcli.copy_run(run_dir(c.work, name), run)
        c.export(run, "lammps-data")
        c.export(run, "lammps-dump")
        data = os.path.join(run, f"frame_{FRAMES - 1}.data")
        dump = os.path.join(run, f"frame_{FRAMES - 1}.dump")
        step = int(open(dump).read().splitlines()[1])
        pr = c.probe_json(data)
        jf_p = [v + k for v, k in zip(pr["virial"], pr["kinetic"])]
        n = pr["n"]

        res = lammps(c, data, c.path(f"{name}-f1.dump"), nsteps=1)
        worst, bad = compare_forces(res["forces"], pr["forces"])
        rv, rp = tensor_rel(res["virial"], pr["virial"]), tensor_rel(res["pressure"], jf_p)
        problems = []
        if len(res["forces"]) != n or bad:
            problems.append(f"{len(bad)} of {n} atoms beyond 1e-10 (worst {worst:.3g})")
        if rv > 1e-10 or rp > 1e-10:
            problems.append(f"virial rel {rv:.3g}, pressure rel {rp:.3g}")
        rep.check(f"{name}.forces_and_stress", problems,
                  f"N = {n}: per-atom forces max rel diff {worst:.2e}; virial tensor {rv:.2e}; pressure tensor "
                  f"(kinetic via temp/deform + virial) {rp:.2e}; LAMMPS Pxy {res['pressure'][3]:.12g} vs jamflow "
                  f"{jf_p[3]:.12g}, P {sum(res['pressure'][:3]) / 3:.12g} vs {sum(jf_p[:3]) / 3:.12g}")

        # The dump read back by LAMMPS itself (read_dump ... box yes): its triclinic bounds and tilt give the same.
        res_d = lammps(c, data, c.path(f"{name}-fd.dump"), nsteps=1, dump=dump, step=step)
        worst_d, bad_d = compare_forces(res_d["forces"], pr["forces"])
        rep.check(f"{name}.read_dump", [f"{len(bad_d)} atoms beyond 1e-10 (worst {worst_d:.3g})"] if bad_d else [],
                  f"forces from the dump: max rel diff {worst_d:.2e}")

        # Sharpness: each mistake misses by far more than the tolerance.
        with open(data) as f:
            text = f.read()
        L = float(next(l for l in text.splitlines() if l.endswith("xlo xhi")).split()[1])
        xy_line = next(l for l in text.splitlines() if l.endswith("xy xz yz"))
        flipped = c.path(f"{name}-flipped.data")
        with open(flipped, "w") as f:
            f.write(text.replace(xy_line, f"{-float(xy_line.split()[0])!r} 0 0 xy xz yz"))
        wf, bf = compare_forces(lammps(c, flipped, c.path(f"{name}-ff.dump"))["forces"], pr["forces"])
        atoms = {int(l.split()[0]): float(l.split()[5]) for l in text.split("Atoms # sphere\n\n")[1]
                 .split("\n\nVelocities")[0].splitlines()}
        vel_part = text.split("Velocities\n\n")[1]
        fluct_rows = []
        for l in vel_part.splitlines():
            f = l.split()
            f[1] = repr(float(f[1]) - RATE * atoms[int(f[0])])
            fluct_rows.append(" ".join(f))
        fluct = c.path(f"{name}-fluct.data")
        with open(fluct, "w") as f:
            f.write(text.split("Velocities\n\n")[0] + "Velocities\n\n" + "\n".join(fluct_rows) + "\n")
        wv, bv = compare_forces(lammps(c, fluct, c.path(f"{name}-fv.dump"))["forces"], pr["forces"])
        # run 0: fix deform's velocity rate is (tilt_stop - tilt_start) / (run length), zero for a zero-step run,
        # so ghosts across the y boundary get no +-rate*L: exactly the atoms with a contact across y disagree.
        r0 = lammps(c, data, c.path(f"{name}-f0.dump"), nsteps=0)
        w0, b0 = compare_forces(r0["forces"], pr["forces"])
        pos = read_data(data)["atoms"]
        ids = sorted(pos)
        crossing = set()
        for a, b, _ in pr["contacts"]:
            if abs(pos[ids[a]][2] - pos[ids[b]][2]) > L / 2:
                crossing.update((a, b))
        problems = []
        if len(bf) < 10 or wf < 1e-3:
            problems.append(f"flipped tilt: only {len(bf)} atoms off (worst {wf:.3g})")
        if len(bv) < n // 2 or wv < 1e-3:
            problems.append(f"fluctuation velocities: only {len(bv)} atoms off (worst {wv:.3g})")
        if set(b0) != crossing or w0 < 1e-3:
            problems.append(f"run 0: {len(b0)} atoms off, {len(crossing)} with a contact across y (worst {w0:.3g})")
        rep.check(f"{name}.comparison_is_sharp", problems,
                  f"flipped tilt: {len(bf)} atoms off (max rel {wf:.3g}); fluctuation velocities: {len(bv)} atoms "
                  f"(max {wv:.3g}); run 0: {len(b0)} atoms off, all and only those with a contact across y "
                  f"({len(crossing)}), max {w0:.3g}")


# ---------------------------------------------------------------- run --from FILE
def first_row(path):
    return thermo_rows(os.path.join(path, "thermo.csv"))[0]


def compare_rows(got, want, columns, rel):
    problems = []
    for col in columns:
        a, b = float(got[col]), float(want[col])
        if abs(a - b) > rel * max(abs(b), 1e-300):
            problems.append(f"{col}: {got[col]} vs {want[col]}")
    return problems


def case_roundtrip(c):
    rep = c.report
    zero = {"run.strain": "0", "run.warmup_strain": "0", "shear.rate": str(RATE)}
    for name in RUNS:
        run = c.path(name)
        jfcli.copy_run(run_dir(c.work, name), run)
        rows = {int(float(r["step"])): r for r in thermo_rows(os.path.join(run, "thermo.csv"))}
        src_cfg = open(os.path.join(run, "config.toml")).read()
        for frame in (FRAMES - 1, 0):
            c.export(run, "lammps-data", "--frame", str(frame), "-o", c.path(f"{name}-{frame}.data"))
            c.export(run, "gsd", "--frame", str(frame), "-o", c.path(f"{name}-{frame}.gsd"))
            step = (frame + 1) * 100
            for fmt, rel in (("data", 1e-10), ("gsd", 2e-4)):
                out = c.path(f"{name}-{frame}-{fmt}-run")
                rc, _, err = c.jf.run("run", "-o", out, "--from", c.path(f"{name}-{frame}.{fmt}"),
                                      *jfcli.set_args(zero), "--threads", "1", "--quiet")
                if rc != 0:
                    rep.fail(f"{name}.from_{fmt}_frame{frame}", f"exit {rc}: {err.strip()}")
                    continue
                problems = compare_rows(first_row(out), rows[step], POSITION_COLUMNS, rel)
                cfg = open(os.path.join(out, "config.toml")).read()
                for key in ("n", "phi", "dispersity"):
                    want = re.search(rf"^{key} = .*$", src_cfg, re.M).group(0)
                    got = re.search(rf"^{key} = .*$", cfg, re.M).group(0)
                    if fmt == "data" and got != want:
                        problems.append(f"config.toml: {got!r} vs the source's {want!r}")
                rep.check(f"{name}.from_{fmt}_frame{frame}", problems,
                          f"first row = source step {step} in {', '.join(POSITION_COLUMNS)} (rel {rel:g})")

    # A GSD file written by gsd.hoomd itself (two frames, the second with only the positions changed: the schema
    # then takes the other chunks from frame 0), read with --frame.
    if not have_gsd():
        rep.skip("gsd_written_by_gsd_hoomd", "python3-gsd is not installed")
        return
    import gsd.hoomd
    import numpy as np

    src = gsd.hoomd.open(c.path(f"mono-{FRAMES - 1}.gsd"), "rb")[0]
    snap = gsd.hoomd.Snapshot()
    snap.configuration.box = src.configuration.box
    snap.configuration.step = 7
    snap.particles.N = src.particles.N
    snap.particles.types = src.particles.types
    snap.particles.typeid = src.particles.typeid
    snap.particles.position = src.particles.position
    snap.particles.diameter = src.particles.diameter
    snap.particles.velocity = src.particles.velocity
    snap.log["jamflow/shear_rate"] = np.array([RATE])
    path = c.path("by-gsd-hoomd.gsd")
    with gsd.hoomd.open(path, "wb") as t:
        t.append(snap)
        moved = gsd.hoomd.Snapshot()
        moved.configuration.box = src.configuration.box
        moved.particles.N = src.particles.N
        moved.particles.position = src.particles.position + np.float32(0.01)
        t.append(moved)
    got = {}
    for frame in ("0", "1"):
        out = c.path(f"by-gsd-hoomd-{frame}")
        rc, _, err = c.jf.run("run", "-o", out, "--from", path, "--frame", frame, *jfcli.set_args(zero), "--threads",
                              "1", "--quiet")
        if rc != 0:
            rep.fail("gsd_written_by_gsd_hoomd", f"--frame {frame}: exit {rc}: {err.strip()}")
            return
        got[frame] = first_row(out)
    ours = first_row(c.path(f"mono-{FRAMES - 1}-gsd-run"))
    problems = compare_rows(got["0"], ours, POSITION_COLUMNS, 1e-12)
    # frame 1: every particle moved by the same vector: positions-only columns unchanged, velocities from frame 0
    problems += compare_rows(got["1"], ours, POSITION_COLUMNS, 2e-4)
    rep.check("gsd_written_by_gsd_hoomd", problems, "frame 0 = jamflow's own GSD; frame 1 (positions only) takes "
              "the rest from frame 0")


# ---------------------------------------------------------------- bad input
def case_bad_input(c):
    rep = c.report
    run = c.path("run")
    jfcli.copy_run(run_dir(c.work, "mono"), run)
    c.export(run, "lammps-data", "-o", c.path("good.data"))
    good = open(c.path("good.data")).read()
    lines = good.splitlines()

    def edit(name, fn):
        p = c.path(name)
        with open(p, "w") as f:
            f.write(fn(good))
        return p

    def replace_line(suffix, new):
        return lambda t: "\n".join(new if l.endswith(suffix) else l for l in t.splitlines()) + "\n"

    L = float(next(l for l in lines if l.endswith("xlo xhi")).split()[1])
    files = {
        "noncubic": edit("noncubic.data", replace_line("ylo yhi", f"0 {L * 1.1!r} ylo yhi")),
        "xz": edit("xz.data", replace_line("xy xz yz", "0.5 0.25 0 xy xz yz")),
        "atomic": edit("atomic.data", lambda t: t.replace("Atoms # sphere", "Atoms # atomic")),
        "no_atoms": edit("no_atoms.data", lambda t: t.split("Atoms # sphere")[0]),
        # atom 1 with d = 2 (density 6/(8 pi): mass 1, so the diameter is what is refused)
        "diameter": edit("diameter.data",
                         lambda t: t.replace("\n1 1 1 1.909859317102744 ", "\n1 1 2 0.23873241463784301 ", 1)),
        "truncated": edit("truncated.data", lambda t: t[: t.rindex("\n", 0, len(t) // 2) + 1]),
    }
    if have_gsd():
        import gsd.hoomd
        import numpy as np

        s = gsd.hoomd.Snapshot()
        s.configuration.box = [8, 8, 0, 0, 0, 0]
        s.configuration.dimensions = 2
        s.particles.N = 2
        s.particles.position = np.array([[0, 0, 0], [1, 0, 0]], dtype=np.float32)
        files["2d"] = c.path("2d.gsd")
        with gsd.hoomd.open(files["2d"], "wb") as t:
            t.append(s)
    c.export(run, "gsd", "-o", c.path("good.gsd"))
    raw = jfcli.read_bytes(c.path("good.gsd"))
    jfcli.write_bytes(c.path("cut.gsd"), raw[: len(raw) // 2])
    files["cut_gsd"] = c.path("cut.gsd")
    os.makedirs(c.path("empty"), exist_ok=True)
    jfcli.write_bytes(c.path("broken.h5"), b"not an HDF5 file\n" * 50)

    new = c.path("new")  # never created
    zero = jfcli.set_args({"run.strain": "0", "run.warmup_strain": "0"})
    cases = [
        ("from_noncubic", ["run", "-o", new, "--from", files["noncubic"], *zero], r"not cubic"),
        ("from_xz", ["run", "-o", new, "--from", files["xz"], *zero], r"xz = 0\.25.*xz = yz = 0"),
        ("from_atom_style", ["run", "-o", new, "--from", files["atomic"], *zero], r"atom style 'atomic'"),
        ("from_no_atoms", ["run", "-o", new, "--from", files["no_atoms"], *zero], r"no Atoms section"),
        ("from_diameter", ["run", "-o", new, "--from", files["diameter"], *zero], r"diameter 2\b"),
        ("from_truncated", ["run", "-o", new, "--from", files["truncated"], *zero], r"header says 1000 atoms"),
        ("from_count_conflict", ["run", "-o", new, "--from", c.path("good.data"), "--set", "system.n=999", *zero],
         r"system\.n = 999 conflicts with the file's 1000 particles"),
        ("from_phi_conflict", ["run", "-o", new, "--from", c.path("good.data"), "--set", "system.phi=0.6", *zero],
         r"system\.phi = 0\.6 conflicts"),
        ("from_dispersity_conflict", ["run", "-o", new, "--from", c.path("good.data"), "--set",
                                      "system.dispersity=bi", *zero], r"system\.dispersity = \"bi\" conflicts"),
        ("from_frame_data", ["run", "-o", new, "--from", c.path("good.data"), "--frame", "0", *zero],
         r"--frame applies to GSD files only"),
        ("from_frame_gsd", ["run", "-o", new, "--from", c.path("good.gsd"), "--frame", "5", *zero],
         r"--frame 5 is out of range: the file has 1 frame"),
        ("from_frame_dir", ["run", "-o", new, "--from", run, "--frame", "0", *zero], r"--frame selects a frame of a GSD"),
        ("from_cut_gsd", ["run", "-o", new, "--from", files["cut_gsd"], *zero], r"corrupt"),
        ("export_missing", ["export", c.path("nope"), "--format", "gsd"], r"'.*nope' does not exist"),
        ("export_no_trajectory", ["export", c.path("empty"), "--format", "gsd"], r"no trajectory\.h5"),
        ("export_broken_trajectory", ["export", c.path("broken.h5"), "--format", "gsd"], r"broken\.h5"),
        ("export_format", ["export", run, "--format", "pdb"], r"unknown --format 'pdb' \(formats: gsd, lammps-data"),
        ("export_frame", ["export", run, "--format", "gsd", "--frame", "3"], r"--frame 3 is out of range.*3 frames"),
        ("export_output_dir_missing", ["export", run, "--format", "gsd", "-o", c.path("no", "x.gsd")],
         r"no directory"),
        ("export_output_exists", ["export", run, "--format", "lammps-data", "-o", c.path("good.data")],
         r"exists: use --force"),
    ]
    if "2d" in files:
        cases.append(("from_2d_gsd", ["run", "-o", new, "--from", files["2d"], *zero], r"two-dimensional"))
    else:
        rep.skip("from_2d_gsd", "python3-gsd is not installed")
    for label, args, pattern in cases:
        before = {p: jfcli.file_hashes(p) for p in (run, c.path("good.data"), c.path("good.gsd"))}
        rc, _, err = c.jf.run(*args, timeout=60)
        lines_err = [l for l in err.splitlines() if l.strip()]
        problems = []
        if rc != 2:
            problems.append(f"exit {jfcli.signal_name(rc)}")
        if len(lines_err) != 1 or not lines_err[0].startswith("jamflow: error:"):
            problems.append(f"stderr is not one error line: {lines_err[:3]}")
        if not re.search(pattern, err):
            problems.append(f"stderr does not match /{pattern}/")
        if jfcli.CRASH_PATTERNS.search(err):
            problems.append("crash text in stderr")
        if os.path.exists(new):
            problems.append(f"{new} was created")
            jfcli.remove(new)
        for p, h in before.items():
            if jfcli.file_hashes(p) != h:
                problems.append(f"{p} modified")
        temp = [f for f in os.listdir(c.dir) if ".tmp" in f]
        if temp:
            problems.append(f"temporary files left: {temp}")
        rep.check(label, problems, lines_err[0] if lines_err else "")


CASES = {"formats": case_formats, "lammps": case_lammps, "roundtrip": case_roundtrip, "bad_input": case_bad_input}


def main():
    if len(sys.argv) != 5:
        print(f"usage: {sys.argv[0]} JAMFLOW_BIN WORK_DIR PROBE_BIN CASE", file=sys.stderr)
        return 2
    jf, work, probe, name = jfcli.Jamflow(sys.argv[1]), os.path.abspath(sys.argv[2]), sys.argv[3], sys.argv[4]
    if name == "fixture":
        build_fixture(jf, work)
        print("fixture:", fixture_dir(work))
        return 0
    if name in ("formats",) and not have_gsd():
        print("SKIP: python3-gsd (gsd.hoomd) is not installed")
        return jfcli.SKIP
    if not os.path.isdir(fixture_dir(work)):
        build_fixture(jf, work)
    c = Case(jf, work, probe, name)
    try:
        CASES[name](c)
    except Exception as e:  # a broken step is a failure with its reason, not a traceback
        c.report.fail(name, f"{type(e).__name__}: {e}")
    return c.report.finish()


if __name__ == "__main__":
    sys.exit(main())

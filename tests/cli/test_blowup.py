#!/usr/bin/env python3
"""Numerical blow-up (issue 6, part 4).

  python3 test_blowup.py JAMFLOW_BIN WORK_DIR MODE
MODE
  config   A config that passes validation and blows up: shear.rate = 30 with run.dt = 0.125 (the stability bound
           for k = 1, zeta = 2) moves the Lees-Edwards images by 3.75 box lengths per step; the kinetic energy
           grows by orders of magnitude per step from about step 40. Expected: exit 3 within 30 s, one stderr
           line naming the step and a likely cause, a valid checkpoint kept.
  nan      Detection through the real CLI path: a finished run's checkpoint gets a NaN velocity (size and CRC
           re-sealed, so the file is "valid"), then the run is extended with --resume (run.strain is not a physics
           key). Expected: exit 3, one line "numerical failure: ... step N ... likely cause ...", N within one
           thermo interval of the checkpoint's step, checkpoint.bin still valid and unchanged.
"""

import os
import re
import struct
import sys

import jfcli
from jfcli import fast, set_args

TIMEOUT = 30


def check_diagnosis(rc, err, problems, step_range=None):
    lines = [l for l in err.replace("\r", "\n").splitlines() if l.strip()]
    shown = " | ".join(l.strip() for l in lines[-3:]) or "(empty stderr)"
    if rc == "timeout":
        problems.append(f"no exit within {TIMEOUT} s (the blow-up is not detected: the process keeps stepping); "
                        f"stderr: {shown}")
        return
    if rc != 3:
        problems.append(f"expected exit 3, got {jfcli.signal_name(rc)}: {shown}")
    diag = [l for l in lines if "numerical" in l]
    if len(diag) != 1:
        problems.append(f"expected one diagnosis line, got: {shown}")
        return
    m = re.search(r"step (\d+)", diag[0])
    if not m:
        problems.append(f"the diagnosis does not name the step: {diag[0]}")
    elif step_range and not step_range[0] <= int(m.group(1)) <= step_range[1]:
        problems.append(f"the diagnosis names step {m.group(1)}, expected {step_range[0]}..{step_range[1]}")
    if not re.search(r"likely cause", diag[0]):
        problems.append(f"the diagnosis gives no likely cause: {diag[0]}")
    if jfcli.CRASH_PATTERNS.search(err):
        problems.append(f"crash text on stderr: {shown}")


def main():
    jf, work, rest = jfcli.main_args()
    mode = rest[0] if rest else "nan"
    root = work
    work = jfcli.fresh_dir(os.path.join(work, "blowup", mode))
    rep = jfcli.Report(f"numerical blow-up ({mode})")
    problems = []
    if mode == "config":
        cfg = fast(shear__rate=30, run__dt=0.125, run__warmup_strain=0, run__strain=3000,
                   output__thermo_every=3.75, output__checkpoint_every=37.5, output__snapshot_every=0)
        d = os.path.join(work, "run")
        rc, _, err = jf.run("run", "-o", d, *set_args(cfg), "--threads", "1", timeout=TIMEOUT)
        check_diagnosis(rc, err, problems)
        ck = os.path.join(d, "checkpoint.bin")
        if rc != "timeout" and not (os.path.exists(ck) and jfcli.checkpoint_valid(jfcli.read_bytes(ck))):
            problems.append("no valid checkpoint kept")
        rows = open(os.path.join(d, "thermo.csv")).read().splitlines() if os.path.exists(
            os.path.join(d, "thermo.csv")) else []
        last = rows[-1].split(",") if len(rows) > 1 else []
        detail = f"exit {rc}; last thermo row: step {last[0]}, T = {last[5]}" if last else f"exit {rc}"
        if problems and last:
            problems.append(f"last thermo row written: step {last[0]}, T = {last[5]}")
        rep.check("legal config that blows up: exit 3 with a diagnosis", problems, detail)
    else:
        base = jfcli.build_fixture(jf, root)
        d = os.path.join(work, "run")
        jfcli.copy_run(os.path.join(base, "base"), d)
        ck = os.path.join(d, "checkpoint.bin")
        data = bytearray(jfcli.read_bytes(ck))
        lay = jfcli.checkpoint_layout(bytes(data))
        struct.pack_into("<d", data, lay["vx"] + 8 * 7, float("nan"))
        data = jfcli.checkpoint_reseal(bytes(data))
        jfcli.write_bytes(ck, data)
        os.remove(os.path.join(d, "checkpoint.prev.bin"))
        before = jfcli.file_hashes(ck)
        step0 = lay["step"]
        cfg = fast(run__strain=1.0)
        rc, _, err = jf.run("run", "-o", d, "--resume", *set_args(cfg), "--threads", "1", "--quiet", timeout=TIMEOUT)
        # thermo every 0.01 strain = 5 steps: detected at the first thermo sample after the checkpoint.
        check_diagnosis(rc, err, problems, step_range=(step0 + 1, step0 + 5))
        if jfcli.file_hashes(ck) != before:
            problems.append("checkpoint.bin changed (the last checkpoint should be kept)")
        diag = [l for l in err.splitlines() if "numerical" in l]
        rep.check("NaN in the state: exit 3 with a diagnosis", problems, diag[0] if diag else "")
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

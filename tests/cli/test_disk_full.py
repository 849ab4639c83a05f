#!/usr/bin/env python3
"""Disk full (issue 6, part 3).

  python3 test_disk_full.py JAMFLOW_BIN WORK_DIR MODE
MODE
  checkpoint   `ulimit -f` (SIGXFSZ ignored, so write() fails with EFBIG) a little below the size of the last
               checkpoints (no trajectory): the run stops with exit 2 and one line naming the file; checkpoint.bin
               is still valid, no *.tmp is left; resuming without the limit finishes byte-identical to a run that
               never hit the limit.
  trajectory   the limit hit by trajectory.h5 (one frame every 0.01 strain outgrows the checkpoint): the same
               contract (a clear error naming trajectory.h5, then a working resume).
  small        a 16 KiB limit from the start (default outputs): exit 2 with one clear line, no crash.
  after_fallback
               checkpoint.bin corrupt, checkpoint.prev.bin valid (an interrupted run): --resume falls back to
               checkpoint.prev.bin, then hits the limit at its first checkpoint. A valid checkpoint must remain
               (the corrupt checkpoint.bin must not be rotated over the only good one) and a resume once space is
               back finishes byte-identical.
  tmpfs        a real ENOSPC: a small tmpfs mounted in a private mount namespace (unshare -m; skipped where that is
               not allowed); same contract as 'checkpoint', with the trajectory on.
"""

import os
import re
import shlex
import signal
import subprocess
import sys

import jfcli
from jfcli import fast, set_args


def limited(jf, args, kib):
    """Runs jamflow under `ulimit -f KIB` with SIGXFSZ ignored; returns (rc, stderr)."""
    script = f"trap '' XFSZ; ulimit -f {kib}; exec {' '.join(shlex.quote(a) for a in jf.cmd(*args))}"
    p = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=300, errors="replace")
    return p.returncode, p.stderr


def in_tmpfs(jf, args, mnt, kib, copy_to):
    """Runs jamflow with a tmpfs of KIB KiB at `mnt` (private mount namespace); copies `mnt`/run to `copy_to`."""
    script = ('mount -t tmpfs -o size="$1"k tmpfs "$2" || exit 125; shift 3; "$@"; rc=$?; '
              f'cp -a {shlex.quote(mnt)}/run {shlex.quote(copy_to)}; exit $rc')
    p = subprocess.run(["unshare", "-m", "sh", "-c", script, "sh", str(kib), mnt, "--", *jf.cmd(*args)],
                       capture_output=True, text=True, timeout=300, errors="replace")
    return p.returncode, p.stderr


def check_error(rc, err, file_pat, problems):
    lines = [l for l in err.splitlines() if l.strip()]
    shown = " | ".join(l.strip() for l in lines[:4]) or "(empty stderr)"
    if rc != 2:
        how = jfcli.signal_name(-(rc - 128)) + f" (status {rc})" if rc > 128 else jfcli.signal_name(rc)
        problems.append(f"expected exit 2, got {how}: {shown}")
    # One error line, optionally preceded by one warning (e.g. the fallback to checkpoint.prev.bin).
    errors = [l for l in lines if not l.startswith("jamflow: warning:")]
    if len(errors) != 1 or not errors[0].startswith("jamflow:") or len(lines) > 2:
        problems.append(f"expected one 'jamflow:' error line on stderr, got: {shown}")
    if not re.search(file_pat, err):
        problems.append(f"the message does not name /{file_pat}/: {shown}")
    if not re.search(r"File too large|No space left|disk full|EFBIG|ENOSPC", err, re.I):
        problems.append(f"the message does not say the disk/file limit was hit: {shown}")
    if jfcli.CRASH_PATTERNS.search(err):
        problems.append(f"crash text on stderr: {shown}")


def resume_matches(jf, d, cfg, ref, problems):
    tmp = [f for f in os.listdir(d) if f.endswith(".tmp")]
    if tmp:
        problems.append(f"temporary files left: {tmp}")
    valid = [f for f in ("checkpoint.bin", "checkpoint.prev.bin")
             if os.path.exists(os.path.join(d, f)) and jfcli.checkpoint_valid(jfcli.read_bytes(os.path.join(d, f)))]
    if not valid:
        problems.append("no valid checkpoint (checkpoint.bin or checkpoint.prev.bin) after the failure")
        return
    rc, _, err = jf.run("run", "-o", d, "--resume", *set_args(cfg), "--threads", "1", "--quiet", timeout=300)
    if rc == 2 and "move it away" in err and os.path.exists(os.path.join(d, "trajectory.h5")):
        # The documented recovery when a full disk damaged the HDF5 trajectory: move it away and resume;
        # the run continues exactly (thermo.csv, summary) with new frames in a new file.
        os.rename(os.path.join(d, "trajectory.h5"), os.path.join(d, "trajectory.damaged.h5"))
        rc, _, err = jf.run("run", "-o", d, "--resume", *set_args(cfg), "--threads", "1", "--quiet", timeout=300)
        os.remove(os.path.join(d, "trajectory.damaged.h5"))
    if rc != 0:
        problems.append(f"--resume once space is back exited {jfcli.signal_name(rc)}: {err.strip()}")
        return
    problems += jfcli.compare_runs(ref, d)


def main():
    jf, work, rest = jfcli.main_args()
    mode = rest[0] if rest else "checkpoint"
    work = jfcli.fresh_dir(os.path.join(work, "disk_full", mode))
    rep = jfcli.Report(f"disk full ({mode})")
    problems = []
    cfg = {
        "checkpoint": fast(output__snapshot_every=0),
        "trajectory": fast(output__snapshot_every=0.01),
        "small": fast(),
        "after_fallback": fast(output__snapshot_every=0),
        "tmpfs": fast(output__snapshot_every=0.02),
    }[mode]
    ref = os.path.join(work, "reference")
    rc, _, err = jf.run("run", "-o", ref, *set_args(cfg), "--threads", "1", "--quiet", timeout=300)
    if rc != 0:
        rep.fail("reference run", f"{jfcli.signal_name(rc)}: {err.strip()}")
        return rep.finish()
    F = os.path.getsize(os.path.join(ref, "checkpoint.bin"))
    d = os.path.join(work, "run")
    args = ["run", "-o", d, *set_args(cfg), "--threads", "1", "--quiet"]
    if mode == "checkpoint":
        kib = (F - 6000) // 1024  # the last few checkpoints no longer fit
        rc, err = limited(jf, args, kib)
        check_error(rc, err, r"checkpoint", problems)
        resume_matches(jf, d, cfg, ref, problems)
        detail = f"ulimit -f {kib} (final checkpoint {F} B)"
    elif mode == "trajectory":
        T = os.path.getsize(os.path.join(ref, "trajectory.h5"))
        kib = (F + 200_000) // 1024
        if T <= kib * 1024:
            rep.skip("trajectory", f"trajectory.h5 ({T} B) does not outgrow checkpoint.bin ({F} B) in this config")
            return rep.finish()
        rc, err = limited(jf, args, kib)
        check_error(rc, err, r"trajectory\.h5", problems)
        resume_matches(jf, d, cfg, ref, problems)
        detail = f"ulimit -f {kib} (trajectory {T} B, checkpoint {F} B)"
    elif mode == "after_fallback":
        p = jf.start(*args)
        prev = os.path.join(d, "checkpoint.prev.bin")
        jfcli.wait_for(lambda: os.path.exists(prev) or p.poll() is not None, timeout=120)
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=60)
        ck = os.path.join(d, "checkpoint.bin")
        b = bytearray(jfcli.read_bytes(ck))
        b[len(b) // 2] ^= 0x01
        jfcli.write_bytes(ck, bytes(b))
        kib = (len(b) - 100_000) // 1024  # no new checkpoint fits
        rc, err = limited(jf, ["run", "-o", d, "--resume", *args[3:]], kib)
        check_error(rc, err, r"checkpoint", problems)
        resume_matches(jf, d, cfg, ref, problems)
        detail = f"SIGTERM exit {p.returncode}, then ulimit -f {kib}"
    elif mode == "small":
        kib = 16
        rc, err = limited(jf, args, kib)
        check_error(rc, err, r"thermo\.csv|trajectory\.h5|checkpoint|config\.toml", problems)
        detail = f"ulimit -f {kib}"
    else:
        mnt = jfcli.fresh_dir(os.path.join(work, "mnt"))
        T = os.path.getsize(os.path.join(ref, "trajectory.h5"))
        # Room for two checkpoints (checkpoint.prev.bin + checkpoint.bin.tmp while a new one is written) and
        # half the trajectory.
        kib = (2 * F + T // 2) // 1024
        rc, err = in_tmpfs(jf, [*args[:2], os.path.join(mnt, "run"), *args[3:]], mnt, kib, d)
        if rc == 125 or "unshare" in err and rc != 2:
            rep.skip("tmpfs", f"cannot mount a tmpfs in a private mount namespace: {err.strip()}")
            return rep.finish()
        check_error(rc, err, r"mnt/run/", problems)
        if os.path.isdir(d):
            resume_matches(jf, d, cfg, ref, problems)
        else:
            problems.append("the run directory could not be copied out of the tmpfs")
        detail = f"tmpfs of {kib} KiB: {err.strip()}"
    rep.check(f"disk full ({mode}): clear error, valid checkpoint, resume identical", problems, detail)
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

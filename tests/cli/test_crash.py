#!/usr/bin/env python3
"""Crash safety (issue 6, part 2).

  python3 test_crash.py JAMFLOW_BIN WORK_DIR sigkill [--kills K] [--threads T] [--seed S]
      An uninterrupted reference run, then the same run SIGKILLed at K (default 12) pseudo-random moments
      (deterministic seed; every third kill is aimed at the moment a checkpoint is being written, i.e. while
      checkpoint.bin.tmp exists), each followed by `--resume` (or, if it died before its first checkpoint, a fresh
      start with --force) until it finishes. Asserts: checkpoint.bin is valid after every kill (atomic replace),
      every resume exits 0 or is killed by us, and the final thermo.csv and every other result file are
      byte-identical to the reference and summary.json is identical except wall_seconds, ns_per_particle_step
      and threads.
  python3 test_crash.py JAMFLOW_BIN WORK_DIR sigint|sigterm
      SIGINT / SIGTERM during stepping (twice: in the first run and in the resumed one): exit code 130 / 143, a
      one-line notice naming --resume, a valid checkpoint; the resumed run finishes byte-identical.
  python3 test_crash.py JAMFLOW_BIN WORK_DIR fallback
      An interrupted run whose checkpoint.bin is then corrupted: --resume falls back to checkpoint.prev.bin and
      still finishes byte-identical.
"""

import argparse
import os
import random
import signal
import sys
import time

import jfcli
from jfcli import fast, set_args

# Long enough for a dozen kills (about 1100 steps, 44 checkpoints, 22 trajectory frames).
KILL_CFG = fast(run__strain=2.0, output__snapshot_every=0.1)
# Long enough (about 1100 steps) that the resumed run is still stepping when the signal is sent.
SIGNAL_CFG = fast(run__strain=2.0, output__snapshot_every=0.1)


def reference(jf, work, name, cfg, threads):
    """Uninterrupted run; returns (dir, wall seconds, seconds until its first checkpoint appeared)."""
    ref = jfcli.remove(os.path.join(work, name))
    t0 = time.monotonic()
    p = jf.start("run", "-o", ref, *set_args(cfg), "--threads", threads, "--quiet")
    ck = os.path.join(ref, "checkpoint.bin")
    jfcli.wait_for(lambda: os.path.exists(ck) or p.poll() is not None, timeout=300, interval=0.001)
    t_first = time.monotonic() - t0
    _, err = p.communicate(timeout=300)
    if p.returncode != 0:
        raise SystemExit(f"FAIL reference run: {jfcli.signal_name(p.returncode)}: {err.strip()}")
    return ref, time.monotonic() - t0, t_first


def stat_key(path):
    try:
        st = os.stat(path)
        return (st.st_ino, st.st_mtime_ns, st.st_size)
    except FileNotFoundError:
        return None


def ckpt_state(d):
    out = {}
    for name in ("checkpoint.bin", "checkpoint.prev.bin"):
        p = os.path.join(d, name)
        out[name] = None if not os.path.exists(p) else jfcli.checkpoint_valid(jfcli.read_bytes(p))
    return out


def sigkill(jf, work, args, rep):
    threads = str(args.threads)
    ref, t_ref, t_first = reference(jf, work, "kill_reference", KILL_CFG, threads)
    got = jfcli.remove(os.path.join(work, "kill_run"))
    rng = random.Random(args.seed)
    # Kill times: the first one during start-up (before any checkpoint); later ones spread over the stepping
    # (a start without a checkpoint first waits for the start-up time of the reference run).
    mean_gap = max(0.05, (t_ref - t_first) / (args.kills + 4))
    kills = aimed = restarts = attempts = 0
    prev_invalid = only_prev = 0
    problems = []
    log = []
    finished = False
    while not finished and attempts < 6 * args.kills + 20:
        attempts += 1
        have_ckpt = any(ckpt_state(got).values()) if os.path.isdir(got) else False
        if not os.path.isdir(got):
            mode = ["run", "-o", got]
        elif have_ckpt:
            mode = ["run", "-o", got, "--resume"]
        else:
            mode = ["run", "-o", got, "--force"]
            restarts += 1
        # --resume needs the same physics: pass the same overrides every time.
        p = jf.start(*mode, *set_args(KILL_CFG), "--threads", threads, "--quiet")
        want_kill = kills < args.kills
        aim = want_kill and kills % 3 == 2
        t0 = time.monotonic()
        if want_kill:
            if aim:
                # A checkpoint write in progress: checkpoint.bin.tmp appears (or changes: one left by an earlier
                # kill is simply overwritten).
                tmp = os.path.join(got, "checkpoint.bin.tmp")
                old = stat_key(tmp)
                jfcli.wait_for(lambda: stat_key(tmp) not in (None, old) or p.poll() is not None,
                               timeout=4 * t_ref + 5, interval=0.0005)
            else:
                delay = rng.uniform(0.02, 2 * mean_gap)
                if kills == 0:
                    delay = rng.uniform(0.01, 0.9 * t_first)
                elif not have_ckpt:
                    delay += 1.3 * t_first
                jfcli.wait_for(lambda: p.poll() is not None, timeout=delay)
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
                p.wait()
                _, err = p.communicate()
                kills += 1
                aimed += aim
                st = ckpt_state(got)
                how = mode[-1] if mode[-1].startswith("--") else "first start"
                log.append(f"kill {kills} after {time.monotonic() - t0:.3f}s ({how}{', aimed' if aim else ''}): "
                           f"checkpoint.bin {st['checkpoint.bin']}, checkpoint.prev.bin {st['checkpoint.prev.bin']}")
                # checkpoint.bin is replaced atomically; while a new one is written the previous one is
                # checkpoint.prev.bin. So: never an invalid checkpoint.bin, and once a checkpoint existed, always a
                # valid one (checkpoint.bin or checkpoint.prev.bin).
                if st["checkpoint.bin"] is False:
                    problems.append(f"checkpoint.bin invalid after kill {kills}")
                if st["checkpoint.prev.bin"] is False:
                    prev_invalid += 1
                if st["checkpoint.bin"] is None and st["checkpoint.prev.bin"]:
                    only_prev += 1
                if have_ckpt and not (st["checkpoint.bin"] or st["checkpoint.prev.bin"]):
                    problems.append(f"no valid checkpoint left after kill {kills}")
                continue
        _, err = p.communicate(timeout=300)
        rc = p.returncode
        if rc == 0:
            finished = True
        else:
            problems.append(f"{' '.join(mode[:1] + mode[3:])} exited {jfcli.signal_name(rc)}: {err.strip()}")
            break
    for line in log:
        print("  " + line)
    if not finished:
        problems.append(f"run never finished ({attempts} attempts)")
    elif kills < args.kills:
        problems.append(f"only {kills} kills landed (the run finished too early)")
    if finished:
        problems += jfcli.compare_runs(ref, got)
    detail = (f"{kills} SIGKILLs survived ({aimed} during a checkpoint write), {restarts} fresh restarts before a "
              f"first checkpoint, {only_prev} kills left only checkpoint.prev.bin, checkpoint.prev.bin invalid after "
              f"{prev_invalid} kills; threads {threads}; "
              f"reference {t_ref:.1f}s (first checkpoint after {t_first:.2f}s)")
    rep.check(f"sigkill x{args.kills} then --resume: identical results", problems, detail)


def interrupt(jf, work, args, rep, sig):
    threads = str(args.threads)
    name = signal.Signals(sig).name.lower()
    ref, _, _ = reference(jf, work, f"{name}_reference", SIGNAL_CFG, threads)
    got = jfcli.remove(os.path.join(work, f"{name}_run"))
    problems = []
    steps = []
    for round_ in range(2):
        mode = ["run", "-o", got] + (["--resume"] if round_ else [])
        ck = os.path.join(got, "checkpoint.bin")
        before = stat_key(ck)
        # Not --quiet: the notice is part of the contract.
        p = jf.start(*mode, *set_args(SIGNAL_CFG), "--threads", threads)
        # Wait for a new periodic checkpoint: the step loop (and its signal handler) is running. (stat_key: the
        # file can vanish between two looks while the run rotates it into checkpoint.prev.bin.)
        jfcli.wait_for(lambda: stat_key(ck) not in (None, before) or p.poll() is not None, timeout=120)
        time.sleep(0.05 * (round_ + 1))
        if p.poll() is not None:
            problems.append(f"round {round_}: run ended before the signal ({jfcli.signal_name(p.returncode)})")
            break
        p.send_signal(sig)
        try:
            _, err = p.communicate(timeout=60)
        except Exception:
            p.kill()
            problems.append(f"round {round_}: no exit within 60 s of {name.upper()}")
            break
        rc = p.returncode
        if rc != 128 + sig:
            problems.append(f"round {round_}: expected exit {128 + sig}, got {jfcli.signal_name(rc)}: {err.strip()}")
        notice = [l for l in err.replace("\r", "\n").splitlines() if "signal" in l]
        if len(notice) != 1 or "--resume" not in notice[0]:
            problems.append(f"round {round_}: expected one notice naming --resume, got {notice}")
        else:
            steps.append(notice[0].strip())
        if not (os.path.exists(ck) and jfcli.checkpoint_valid(jfcli.read_bytes(ck))):
            problems.append(f"round {round_}: no valid checkpoint.bin after {name.upper()}")
        if os.path.exists(ck + ".tmp"):
            problems.append(f"round {round_}: checkpoint.bin.tmp left behind")
    if not problems:
        rc, _, err = jf.run("run", "-o", got, "--resume", *set_args(SIGNAL_CFG), "--threads", threads, "--quiet",
                            timeout=300)
        if rc != 0:
            problems.append(f"final --resume exited {jfcli.signal_name(rc)}: {err.strip()}")
        else:
            problems += jfcli.compare_runs(ref, got)
    rep.check(f"{name} (exit {128 + sig}) then --resume: identical results", problems, "; ".join(steps))


def fallback(jf, work, args, rep):
    threads = str(args.threads)
    ref, _, _ = reference(jf, work, "fallback_reference", SIGNAL_CFG, threads)
    got = jfcli.remove(os.path.join(work, "fallback_run"))
    problems = []
    ck = os.path.join(got, "checkpoint.bin")
    p = jf.start("run", "-o", got, *set_args(SIGNAL_CFG), "--threads", threads, "--quiet")
    # Two periodic checkpoints, so that checkpoint.prev.bin exists.
    prev = os.path.join(got, "checkpoint.prev.bin")
    jfcli.wait_for(lambda: os.path.exists(prev) or p.poll() is not None, timeout=120)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=60)
    if p.returncode != 143:
        problems.append(f"SIGTERM: expected exit 143, got {jfcli.signal_name(p.returncode)}")
    b = bytearray(jfcli.read_bytes(ck))
    b[len(b) // 2] ^= 0x10
    jfcli.write_bytes(ck, bytes(b))
    rc, _, err = jf.run("run", "-o", got, "--resume", *set_args(SIGNAL_CFG), "--threads", threads, "--quiet",
                        timeout=300)
    if rc != 0:
        problems.append(f"--resume with a corrupt checkpoint.bin and a valid checkpoint.prev.bin exited "
                        f"{jfcli.signal_name(rc)}: {err.strip()}")
    else:
        problems += jfcli.compare_runs(ref, got)
    rep.check("corrupt checkpoint.bin: --resume falls back to checkpoint.prev.bin, identical results", problems)


def main():
    jf, work, rest = jfcli.main_args()
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["sigkill", "sigint", "sigterm", "fallback"])
    ap.add_argument("--kills", type=int, default=12)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=20240613)
    args = ap.parse_args(rest)
    work = os.path.join(work, "crash")
    os.makedirs(work, exist_ok=True)
    rep = jfcli.Report(f"crash safety ({args.mode})")
    if args.mode == "sigkill":
        sigkill(jf, work, args, rep)
    elif args.mode == "fallback":
        fallback(jf, work, args, rep)
    else:
        interrupt(jf, work, args, rep, signal.SIGINT if args.mode == "sigint" else signal.SIGTERM)
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

"""Shared helpers of the jamflow reliability tests (tests/cli/*.py). Standard library only.

Every test script is called as  python3 SCRIPT JAMFLOW_BIN WORK_DIR [options]  (see CMakeLists.txt) and exits
0 (pass), 1 (fail) or 77 (skipped: CTest SKIP_RETURN_CODE).
"""

import hashlib
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
import zlib

SKIP = 77

# OpenMP threads that spin while they wait make --threads 2 runs tens of times slower on a loaded 2-core machine;
# the wait policy changes no result (the tests compare bytes), only the waiting.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

# A small, fast run (about 0.5 s on one core): N = 500, 350 steps, a checkpoint every 25 steps.
FAST = {
    "system.n": "500",
    "shear.rate": "0.1",
    "run.warmup_strain": "0.2",
    "run.strain": "0.5",
    "output.checkpoint_every": "0.05",
}

TIMING_FIELDS = {"wall_seconds", "ns_per_particle_step", "threads"}
# Timing members other modules add to summary.json (e.g. analysis_ns_per_particle_step, hr_seconds_per_snapshot).
TIMING_PATTERN = re.compile(r"seconds|ns_per")

# Text that must never reach a user: crash reports, sanitizer reports, uncaught exceptions, HDF5 error stacks.
CRASH_PATTERNS = re.compile(
    r"Traceback|terminate called|what\(\):|Aborted|Segmentation fault|core dumped|AddressSanitizer|"
    r"UndefinedBehaviorSanitizer|runtime error:|HDF5-DIAG|#0 0x|#1 0x|std::|Assertion .* failed"
)


def printed_unit(text):
    """One unit of the last printed digit of a number as written in thermo.csv."""
    mant, _, exp = text.lower().partition("e")
    decimals = len(mant.split(".", 1)[1]) if "." in mant else 0
    return 10.0 ** ((int(exp) if exp else 0) - decimals)


def set_args(overrides):
    out = []
    for k, v in overrides.items():
        out += ["--set", f"{k}={v}"]
    return out


def fast(**changes):
    """FAST with some keys changed (use section__key=value for section.key)."""
    d = dict(FAST)
    for k, v in changes.items():
        d[k.replace("__", ".")] = str(v)
    return d


class Jamflow:
    def __init__(self, binary):
        self.bin = os.path.abspath(binary)

    def cmd(self, *args):
        return [self.bin, *[str(a) for a in args]]

    def run(self, *args, timeout=120, env=None):
        """Runs jamflow to completion; returns (returncode, stdout, stderr). A timeout is returncode 'timeout'."""
        try:
            p = subprocess.run(self.cmd(*args), capture_output=True, text=True, timeout=timeout, env=env,
                               errors="replace")
            return p.returncode, p.stdout, p.stderr
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
            err = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
            return "timeout", out, err

    def start(self, *args, stderr=subprocess.PIPE):
        return subprocess.Popen(self.cmd(*args), stdout=subprocess.DEVNULL, stderr=stderr, text=True,
                                errors="replace")

    def has_subcommand(self, name):
        """True if `jamflow NAME --help` prints that subcommand's own help (CLI11 prints the top-level help, and
        exits 0, for an unknown subcommand followed by --help)."""
        rc, out, err = self.run(name, "--help", timeout=30)
        if rc != 0:
            return False, out + err
        text = out + err
        usage = [l for l in text.splitlines() if l.lower().startswith("usage:")]
        return bool(usage) and f" {name}" in usage[0], text


def file_hashes(path):
    """{relative path: sha256} of every file under `path` (empty dict when it does not exist)."""
    out = {}
    if not os.path.exists(path):
        return out
    if os.path.isfile(path):
        with open(path, "rb") as f:
            return {".": hashlib.sha256(f.read()).hexdigest()}
    for root, _, files in os.walk(path):
        for name in files:
            p = os.path.join(root, name)
            with open(p, "rb") as f:
                out[os.path.relpath(p, path)] = hashlib.sha256(f.read()).hexdigest()
    return out


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def write_bytes(path, data):
    with open(path, "wb") as f:
        f.write(data)


def copy_run(src, dst):
    if os.path.exists(dst):
        shutil.rmtree(dst)
    shutil.copytree(src, dst)


def remove(path):
    """Removes a file or directory tree if present; returns the path."""
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path)
    elif os.path.lexists(path):
        os.remove(path)
    return path


def fresh_dir(path):
    if os.path.exists(path):
        shutil.rmtree(path)
    os.makedirs(path)
    return path


# ---- checkpoint format (src/jamflow/checkpoint.hpp) ----
#   magic "JAMFLOWC" | u32 version | u32 reserved | u64 payload bytes | u32 CRC-32 | payload
HEADER = 28
CHECKPOINT_VERSION = 3  # kCheckpointVersion


def checkpoint_valid(data):
    if len(data) < HEADER or data[:8] != b"JAMFLOWC":
        return False
    version, _, size, crc = struct.unpack_from("<IIQI", data, 8)
    return version == CHECKPOINT_VERSION and size == len(data) - HEADER and zlib.crc32(data[HEADER:]) == crc


def checkpoint_reseal(data):
    """Recomputes the size and CRC fields of a (patched) checkpoint."""
    payload = data[HEADER:]
    head = bytearray(data[:HEADER])
    struct.pack_into("<QI", head, 16, len(payload), zlib.crc32(payload))
    return bytes(head) + payload


def checkpoint_layout(data):
    """Byte offsets (into the whole file) of the start of the payload's fields, following serializeCheckpoint:
    {'step': value, 'n': particles, 'x'..'dz_nl': element 0 of each double array, 'ix'..'iz', 'id',
    'stride': value, 'nl_count', 'nl_index': element 0, 'nl_index_len': entries}."""
    pos = HEADER
    (clen,) = struct.unpack_from("<Q", data, pos)
    pos += 8 + clen
    (step,) = struct.unpack_from("<q", data, pos)
    pos += 8 + 8  # step, box strain
    out = {"step": step}

    def array(name, size):
        nonlocal pos
        (n,) = struct.unpack_from("<Q", data, pos)
        out[name] = pos + 8
        pos += 8 + size * n
        return n

    for name in ("x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "radius", "dx_na", "dy_na", "dz_na", "dx_nl",
                 "dy_nl", "dz_nl"):
        out["n"] = array(name, 8)
    for name in ("ix", "iy", "iz"):
        array(name, 4)
    array("id", 8)
    (out["stride"],) = struct.unpack_from("<I", data, pos)
    pos += 4 + 8 + 8  # stride, build strain, builds
    array("nl_count", 4)
    out["nl_index_len"] = array("nl_index", 4)
    return out


# ---- results ----
def summary_without_timing(path):
    with open(path) as f:
        d = json.load(f)
    return {k: v for k, v in d.items() if k not in TIMING_FIELDS and not TIMING_PATTERN.search(k)}


def compare_runs(ref_dir, got_dir):
    """Differences between two finished run directories: thermo.csv and every other result file byte for byte,
    summary.json value for value except the timing fields. Checkpoints, the trajectory (HDF5 layout may differ
    after truncation) and config.toml are not compared. Returns a list of problems (empty: identical)."""
    problems = []
    ref_files = {f for f in os.listdir(ref_dir) if os.path.isfile(os.path.join(ref_dir, f))}
    got_files = {f for f in os.listdir(got_dir) if os.path.isfile(os.path.join(got_dir, f))}
    skip = {"checkpoint.bin", "checkpoint.prev.bin", "trajectory.h5", "config.toml", "summary.json",
            "checkpoint.bin.corrupt",  # the unreadable checkpoint a fallback resume keeps for inspection
            ".jamflow.lock"}  # the (empty, unlocked) lock file a killed run leaves
    for name in sorted((ref_files | got_files) - skip):
        if name.endswith(".tmp"):
            problems.append(f"leftover temporary file {name}")
            continue
        if name not in got_files:
            problems.append(f"{name} missing")
            continue
        if name not in ref_files:
            problems.append(f"{name} exists only in the interrupted run")
            continue
        a, b = read_bytes(os.path.join(ref_dir, name)), read_bytes(os.path.join(got_dir, name))
        if a != b:
            where = next((i for i in range(min(len(a), len(b))) if a[i] != b[i]), min(len(a), len(b)))
            line = a[:where].count(b"\n") + 1
            problems.append(f"{name} differs (sizes {len(a)} vs {len(b)}, first difference at byte {where}, line "
                            f"{line})")
    if "summary.json" not in got_files:
        problems.append("summary.json missing")
    else:
        ra = summary_without_timing(os.path.join(ref_dir, "summary.json"))
        rb = summary_without_timing(os.path.join(got_dir, "summary.json"))
        for k in sorted(set(ra) | set(rb)):
            if ra.get(k) != rb.get(k):
                problems.append(f"summary.json: {k}: {ra.get(k)!r} vs {rb.get(k)!r}")
    return problems


def one_error_line(r, says, code=2):
    """A finished subprocess that should have exited `code` with one "jamflow:" line on stderr containing `says`:
    (problems, that line)."""
    lines = [l for l in r.stderr.splitlines() if l.startswith("jamflow:")]
    problems = [] if r.returncode == code else [f"exit {r.returncode}, expected {code}"]
    if len(lines) != 1 or says not in lines[0]:
        problems.append(f"expected one line with {says!r}: {r.stderr[-300:]!r}")
    return problems, lines[0] if lines else ""


def wait_for(predicate, timeout, interval=0.002):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return True
        time.sleep(interval)
    return predicate()


def signal_name(rc):
    if isinstance(rc, int) and rc < 0:
        try:
            return f"killed by {signal.Signals(-rc).name}"
        except ValueError:
            return f"killed by signal {-rc}"
    return f"exit {rc}"


class Report:
    """Collects named checks; prints one line each and a summary; exit status for the script."""

    def __init__(self, title):
        self.title = title
        self.failed = []
        self.passed = 0
        self.skipped = []

    def ok(self, name, detail=""):
        self.passed += 1
        print(f"PASS {name}" + (f": {detail}" if detail else ""), flush=True)

    def fail(self, name, detail):
        self.failed.append(name)
        print(f"FAIL {name}: {detail}", flush=True)

    def skip(self, name, why):
        self.skipped.append(name)
        print(f"SKIP {name}: {why}", flush=True)

    def check(self, name, problems, detail=""):
        if problems:
            self.fail(name, "; ".join(problems))
        else:
            self.ok(name, detail)

    def finish(self):
        print(f"{self.title}: {self.passed} passed, {len(self.failed)} failed, {len(self.skipped)} skipped", flush=True)
        if self.failed:
            print("failed: " + ", ".join(self.failed), flush=True)
            return 1
        if self.skipped and not self.passed:
            return SKIP
        return 0


def main_args():
    if len(sys.argv) < 3:
        print(f"usage: {sys.argv[0]} JAMFLOW_BIN WORK_DIR [args]", file=sys.stderr)
        sys.exit(2)
    return Jamflow(sys.argv[1]), os.path.abspath(sys.argv[2]), sys.argv[3:]


# ---- shared fixture: finished runs that the cases copy (built once by the cli.fixture test) ----
def fixture_dir(work):
    return os.path.join(work, "fixture")


def build_fixture(jf, work, force=False):
    """WORK/fixture/base: a finished FAST run (one thread, with checkpoint.bin and checkpoint.prev.bin);
    WORK/fixture/n600: a zero-strain run of N = 600 (a checkpoint of another system)."""
    final = fixture_dir(work)
    if os.path.isdir(final) and not force:
        return final
    tmp = final + f".tmp{os.getpid()}"
    fresh_dir(tmp)
    rc, _, err = jf.run("run", "-o", os.path.join(tmp, "base"), *set_args(FAST), "--threads", "1", "--quiet")
    if rc != 0:
        raise RuntimeError(f"fixture run failed ({signal_name(rc)}): {err.strip()}")
    rc, _, err = jf.run("run", "-o", os.path.join(tmp, "n600"),
                        *set_args(fast(system__n=600, run__strain=0, run__warmup_strain=0)), "--threads", "1",
                        "--quiet")
    if rc != 0:
        raise RuntimeError(f"fixture run (N = 600) failed ({signal_name(rc)}): {err.strip()}")
    if os.path.exists(final):
        shutil.rmtree(final)
    os.rename(tmp, final)
    return final

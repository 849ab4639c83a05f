#!/usr/bin/env python3
"""Bad-input catalogue (issue 6, part 1).

Every case runs jamflow on one kind of bad input and asserts
  * exit code 2,
  * stderr is one or two non-empty lines starting with "jamflow:" that name the problem (each case lists regular
    expressions that must match: the key, the line, the file, the allowed range ...), with no crash or
    sanitizer report, uncaught-exception text or HDF5 error stack,
  * existing output is untouched (SHA-256 of every file in the protected paths before and after) and paths that
    did not exist are still absent.
Cases that write into a finished run directory use --force where that makes sense: a bad config must be rejected
before --force deletes anything.

  python3 test_bad_input.py JAMFLOW_BIN WORK_DIR [--list | CASE...]     (no CASE: all cases)
Exit status 0 all passed, 1 a case failed, 77 every selected case was skipped.
"""

import os
import re
import shutil
import struct
import subprocess
import sys

import jfcli
from jfcli import FAST, fast, set_args

CASES = {}


def case(name):
    def deco(fn):
        CASES[name] = fn
        return fn

    return deco


class Skip(Exception):
    pass


class Ctx:
    def __init__(self, jf, work, name):
        self.jf = jf
        self.name = name
        self.dir = jfcli.fresh_dir(os.path.join(work, "bad_input", name))
        self.fixture = jfcli.build_fixture(jf, work)
        self.problems = []
        self.subchecks = 0

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def run_copy(self, name="run", source="base"):
        """A copy of a fixture run directory inside this case's folder."""
        dst = self.path(name)
        jfcli.copy_run(os.path.join(self.fixture, source), dst)
        return dst

    def write(self, name, text, binary=False):
        p = self.path(name)
        with open(p, "wb" if binary else "w") as f:
            f.write(text)
        return p

    def expect(self, args, patterns, protect=(), absent=(), label=None, max_lines=2, runner=None, timeout=60):
        """Runs jamflow `args` and checks the contract; problems are collected (prefixed by `label`)."""
        self.subchecks += 1
        before = {p: jfcli.file_hashes(p) for p in protect}
        if runner is None:
            rc, _, err = self.jf.run(*args, timeout=timeout)
        else:
            rc, err = runner(args)
        pre = f"[{label}] " if label else ""
        lines = [l for l in err.splitlines() if l.strip()]
        shown = " | ".join(l.strip() for l in lines[:4]) or "(empty stderr)"
        if rc != 2:
            self.problems.append(f"{pre}expected exit 2, got {jfcli.signal_name(rc)}; stderr: {shown}")
        if not 1 <= len(lines) <= max_lines:
            self.problems.append(f"{pre}expected 1..{max_lines} stderr lines, got {len(lines)}: {shown}")
        elif not lines[-1].startswith("jamflow:"):
            self.problems.append(f"{pre}last stderr line does not start with 'jamflow:': {shown}")
        if jfcli.CRASH_PATTERNS.search(err):
            self.problems.append(f"{pre}crash/trace text in stderr: {shown}")
        for pat in patterns:
            if not re.search(pat, err, re.IGNORECASE):
                self.problems.append(f"{pre}stderr does not match /{pat}/: {shown}")
        for p in protect:
            after = jfcli.file_hashes(p)
            if after != before[p]:
                changed = sorted(k for k in set(before[p]) | set(after) if before[p].get(k) != after.get(k))
                self.problems.append(f"{pre}existing output modified in {p}: {', '.join(changed)}")
        for p in absent:
            if os.path.exists(p):
                what = "files " + ", ".join(sorted(jfcli.file_hashes(p))) if os.path.isdir(p) and os.listdir(p) else "it"
                self.problems.append(f"{pre}{p} was created ({what})")
        return rc, err


def forced(ctx):
    """A finished run copy and the arguments that would replace it: '-o RUN --force'."""
    d = ctx.run_copy()
    return d, ["-o", d, "--force"]


def config_case(ctx, overrides, patterns, extra=()):
    d, out = forced(ctx)
    ctx.expect(["run", *out, *set_args(overrides), *extra], patterns, protect=[d])


# ---------------------------------------------------------------- config: keys, types, values (--set)
@case("unknown_key_did_you_mean")
def _(ctx):
    config_case(ctx, {**FAST, "system.nn": "5"}, [r"unknown key 'system\.nn'", r"did you mean 'system\.n'"])


@case("unknown_section_did_you_mean")
def _(ctx):
    config_case(ctx, {**FAST, "sytem.phi": "0.6"}, [r"unknown key 'sytem\.phi'", r"did you mean 'system\.phi'"])


@case("wrong_type_integer")
def _(ctx):
    config_case(ctx, fast(system__n=1.5), [r"system\.n", r"integer"])


@case("wrong_type_number")
def _(ctx):
    config_case(ctx, fast(system__phi="abc"), [r"system\.phi", r"abc"])


@case("wrong_type_bool")
def _(ctx):
    config_case(ctx, {**FAST, "contact.clip_attractive": "1"}, [r"contact\.clip_attractive", r"true or false"])


@case("missing_value_set")
def _(ctx):
    config_case(ctx, {**FAST, "system.phi": ""}, [r"system\.phi", r"missing value"])


@case("missing_equals_set")
def _(ctx):
    d, out = forced(ctx)
    ctx.expect(["run", *out, *set_args(FAST), "--set", "system.phi"], [r"system\.phi", r"section\.key=value"],
               protect=[d])


@case("n_below_two")
def _(ctx):
    for n in ("1", "0", "-5"):
        d, out = forced(ctx)
        ctx.expect(["run", *out, *set_args(fast(system__n=n))], [rf"system\.n = {n}", r"at least 2"], protect=[d],
                   label=f"n={n}")


@case("n_too_small_for_box")
def _(ctx):
    config_case(ctx, fast(system__n=10), [r"system\.n = 10", r"too small", r"n >= \d+"])


@case("n_too_large")
def _(ctx):
    config_case(ctx, fast(system__n=2000000001), [r"system\.n", r"too large"])


@case("phi_not_positive")
def _(ctx):
    for v in ("0", "-0.1"):
        d, out = forced(ctx)
        ctx.expect(["run", *out, *set_args(fast(system__phi=v))], [rf"system\.phi = {v}", r"\(0, 1\)"], protect=[d],
                   label=f"phi={v}")


@case("phi_not_below_one")
def _(ctx):
    config_case(ctx, fast(system__phi=1.0), [r"system\.phi = 1", r"\(0, 1\)"])


@case("k_not_positive")
def _(ctx):
    for v in ("0", "-1"):
        d, out = forced(ctx)
        ctx.expect(["run", *out, *set_args(fast(contact__k=v))], [rf"contact\.k = {v}", r"> 0"], protect=[d],
                   label=f"k={v}")


@case("zeta_negative")
def _(ctx):
    config_case(ctx, fast(contact__zeta=-0.5), [r"contact\.zeta = -0\.5", r">= 0"])


@case("dt_not_positive")
def _(ctx):
    for v in ("0", "-0.01"):
        d, out = forced(ctx)
        ctx.expect(["run", *out, *set_args(fast(run__dt=v))], [rf"run\.dt = {v}", r"> 0"], protect=[d],
                   label=f"dt={v}")


@case("dt_above_stability_bound")
def _(ctx):
    config_case(ctx, fast(run__dt=0.2), [r"run\.dt = 0\.2", r"stability bound", r"0\.125"])


@case("dt_above_bound_stiff_contact")
def _(ctx):
    # contact.k = 1e6 puts the bound at 0.5/sqrt(2e6) = 3.5e-4: the default dt = 0.02 must be refused.
    config_case(ctx, fast(contact__k="1e6"), [r"run\.dt = 0\.02", r"stability bound", r"0\.0003536"])


@case("strain_negative")
def _(ctx):
    config_case(ctx, fast(run__strain=-1), [r"run\.strain = -1", r">= 0"])


@case("warmup_strain_negative")
def _(ctx):
    config_case(ctx, fast(run__warmup_strain=-0.1), [r"run\.warmup_strain = -0\.1", r">= 0"])


@case("rate_negative")
def _(ctx):
    config_case(ctx, fast(shear__rate=-0.1), [r"shear\.rate = -0\.1", r">= 0"])


@case("rate_zero_with_strain")
def _(ctx):
    config_case(ctx, fast(shear__rate=0), [r"shear\.rate = 0", r"strain"])


@case("skin_out_of_range")
def _(ctx):
    for v in ("0", "3"):
        d, out = forced(ctx)
        ctx.expect(["run", *out, *set_args(fast(run__skin=v))], [rf"run\.skin = {v}", r"\(0, 2\]"], protect=[d],
                   label=f"skin={v}")


@case("thermo_every_invalid")
def _(ctx):
    d, out = forced(ctx)
    ctx.expect(["run", *out, *set_args(fast(output__thermo_every=0))], [r"output\.thermo_every = 0", r"> 0"],
               protect=[d], label="zero")
    d, out = forced(ctx)
    ctx.expect(["run", *out, *set_args(fast(output__thermo_every="1e-4"))],
               [r"output\.thermo_every", r"shorter than one time step"], protect=[d], label="below one step")


@case("checkpoint_or_snapshot_every_negative")
def _(ctx):
    for key in ("output.checkpoint_every", "output.snapshot_every"):
        d, out = forced(ctx)
        ctx.expect(["run", *out, *set_args({**FAST, key: "-1"})], [re.escape(key) + r" = -1", r">= 0"], protect=[d],
                   label=key)


@case("unknown_driving")
def _(ctx):
    config_case(ctx, {**FAST, "shear.driving": "wobble"},
                [r"shear\.driving", r"wobble", r"\"boundary\" or \"sllod\""])


@case("unknown_contact_law")
def _(ctx):
    config_case(ctx, {**FAST, "contact.law": "jkr"}, [r"contact\.law", r"jkr", r"\"hooke\" or \"hertz\""])


@case("unknown_dispersity")
def _(ctx):
    config_case(ctx, {**FAST, "system.dispersity": "poly"}, [r"system\.dispersity", r"poly", r"\"mono\" or \"bi\""])


def config_keys(ctx):
    rc, out, err = ctx.jf.run("run", "--help", timeout=30)
    keys = re.findall(r"^  ([a-z_]+\.[a-z_]+) +\S.*\(default .*\)$", out + err, re.MULTILINE)
    if len(keys) < 10:
        raise RuntimeError(f"cannot read the config keys from 'jamflow run --help' (found {keys})")
    return keys


@case("nan_inf_every_key_set")
def _(ctx):
    """Every config key (from `run --help`) given nan, inf, +inf, -inf through --set: refused naming the key."""
    d = ctx.run_copy()
    for key in config_keys(ctx):
        for v in ("nan", "inf", "+inf", "-inf"):
            ctx.expect(["run", "-o", d, "--force", *set_args(FAST), "--set", f"{key}={v}"], [re.escape(key)],
                       protect=[d], label=f"{key}={v}")


@case("nan_inf_every_key_toml")
def _(ctx):
    """The same through a TOML file: the error names the file, the line and the key."""
    d = ctx.run_copy()
    for key in config_keys(ctx):
        section, leaf = key.split(".")
        for v in ("nan", "inf", "-inf"):
            cfg = ctx.write("cfg.toml", f"# comment\n[{section}]\n{leaf} = {v}\n")
            ctx.expect(["run", cfg, "-o", d, "--force"], [r"cfg\.toml:3", re.escape(key)], protect=[d],
                       label=f"{key} = {v}")


# ---------------------------------------------------------------- config files (TOML)
@case("toml_unknown_key_with_line")
def _(ctx):
    cfg = ctx.write("cfg.toml", "[system]\nn = 500\n\n[contact]\nzetta = 2\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:5", r"unknown key 'contact\.zetta'", r"did you mean 'contact\.zeta'"],
               protect=[d, cfg])


@case("toml_key_outside_section")
def _(ctx):
    cfg = ctx.write("cfg.toml", "n = 500\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:1", r"'n'", r"section", r"system\.n"], protect=[d, cfg])


@case("toml_wrong_type_with_line")
def _(ctx):
    cfg = ctx.write("cfg.toml", "[system]\nn = \"500\"\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:2", r"system\.n", r"integer"], protect=[d, cfg])


@case("toml_missing_value_with_line")
def _(ctx):
    cfg = ctx.write("cfg.toml", "[system]\nn = 500\nphi =\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:3", r"malformed TOML"], protect=[d, cfg])


@case("toml_malformed_header_with_line")
def _(ctx):
    cfg = ctx.write("cfg.toml", "[system]\nn = 500\n\n[contact\nk = 1\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:4", r"malformed TOML"], protect=[d, cfg])


@case("toml_unterminated_string_with_line")
def _(ctx):
    cfg = ctx.write("cfg.toml", "[system]\nn = 500\ndispersity = \"mono\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:3", r"malformed TOML"], protect=[d, cfg])


@case("toml_integer_overflow")
def _(ctx):
    cfg = ctx.write("cfg.toml", "[system]\nn = 99999999999999999999\n")
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:2", r"64 bits|overflow|too large|representable"], protect=[d, cfg])


@case("toml_invalid_utf8")
def _(ctx):
    cfg = ctx.write("cfg.toml", b"[system]\nn = 500 # \xff\xfe\n", binary=True)
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:2", r"utf-8|utf8|malformed"], protect=[d, cfg])


@case("toml_binary_garbage")
def _(ctx):
    cfg = ctx.write("cfg.toml", bytes(range(256)) * 4, binary=True)
    d, out = forced(ctx)
    ctx.expect(["run", cfg, *out], [r"cfg\.toml:\d+", r"malformed"], protect=[d, cfg])


@case("config_file_missing")
def _(ctx):
    d, out = forced(ctx)
    ctx.expect(["run", ctx.path("nope.toml"), *out], [r"nope\.toml"], protect=[d])


@case("config_file_is_directory")
def _(ctx):
    # A directory given as the config must be refused, not read as an empty file (that would silently run the
    # built-in defaults: N = 80000). The fast overrides keep the run short should it be accepted.
    cfgdir = ctx.path("cfgdir")
    os.makedirs(cfgdir)
    out = ctx.path("out")
    ctx.expect(["run", cfgdir, "-o", out, *set_args(fast(run__strain=0, run__warmup_strain=0)), "--quiet"],
               [r"cfgdir"], absent=[out])


# ---------------------------------------------------------------- command line
@case("cli_no_subcommand")
def _(ctx):
    ctx.expect([], [r"subcommand"])


@case("cli_unknown_subcommand")
def _(ctx):
    ctx.expect(["frobnicate"], [r"frobnicate"])


@case("cli_unknown_option")
def _(ctx):
    out = ctx.path("out")
    ctx.expect(["run", "-o", out, "--bogus"], [r"--bogus"], absent=[out])


@case("cli_missing_output")
def _(ctx):
    ctx.expect(["run", *set_args(FAST)], [r"--output|-o"])


@case("cli_threads_invalid")
def _(ctx):
    out = ctx.path("out")
    ctx.expect(["run", "-o", out, *set_args(FAST), "--threads", "-1"], [r"--threads", r"-1"], absent=[out],
               label="-1")
    ctx.expect(["run", "-o", out, *set_args(FAST), "--threads", "abc"], [r"--threads", r"abc"], absent=[out],
               label="abc")


@case("cli_resume_with_force")
def _(ctx):
    d = ctx.run_copy()
    ctx.expect(["run", "-o", d, *set_args(FAST), "--resume", "--force"], [r"--resume", r"--force"], protect=[d])


@case("cli_resume_with_from")
def _(ctx):
    d = ctx.run_copy()
    src = ctx.run_copy("src")
    ctx.expect(["run", "-o", d, *set_args(FAST), "--resume", "--from", src], [r"--resume", r"--from"],
               protect=[d, src])


# ---------------------------------------------------------------- output directory
@case("output_exists_without_resume_or_force")
def _(ctx):
    d = ctx.run_copy()
    ctx.expect(["run", "-o", d, *set_args(FAST)], [re.escape(d), r"exists", r"--resume", r"--force"], protect=[d])


@case("output_is_a_file")
def _(ctx):
    f = ctx.write("results", "precious\n")
    ctx.expect(["run", "-o", f, *set_args(FAST)], [r"results", r"not a directory"], protect=[f])


@case("output_under_a_file")
def _(ctx):
    # Root ignores permission bits, so an unwritable place is a path below a regular file.
    f = ctx.write("results", "precious\n")
    out = os.path.join(f, "run")
    ctx.expect(["run", "-o", out, *set_args(FAST)], [r"results/run", r"cannot create"], protect=[f])


def unshare_runner(mount_opts, mnt):
    """Runs jamflow in a private mount namespace with a tmpfs mounted at `mnt` (None if that is impossible)."""
    probe = subprocess.run(["unshare", "-m", "sh", "-c", f"mount -t tmpfs -o {mount_opts} tmpfs '{mnt}'"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        return None, (probe.stderr or probe.stdout).strip()

    def runner(jf_args, jf):
        script = f"mount -t tmpfs -o {mount_opts} tmpfs \"$1\" && shift && exec \"$@\""
        p = subprocess.run(["unshare", "-m", "sh", "-c", script, "sh", mnt, *jf.cmd(*jf_args)], capture_output=True,
                           text=True, timeout=60, errors="replace")
        return p.returncode, p.stderr

    return runner, ""


@case("output_read_only_filesystem")
def _(ctx):
    mnt = ctx.path("ro")
    os.makedirs(mnt)
    runner, why = unshare_runner("ro,size=64k", mnt)
    if runner is None:
        raise Skip(f"cannot mount a read-only tmpfs in a private namespace (unshare -m): {why}")
    run = lambda a: runner(a, ctx.jf)  # noqa: E731
    ctx.expect(["run", "-o", os.path.join(mnt, "run"), *set_args(FAST)], [r"ro/run", r"read-only"], runner=run,
               label="new dir below the mount")
    # The mount point itself exists (empty): the failure comes when the first file is written.
    ctx.expect(["run", "-o", mnt, *set_args(FAST)], [r"ro", r"read-only"], runner=run, label="the mount point")


# ---------------------------------------------------------------- resume
@case("resume_no_directory")
def _(ctx):
    out = ctx.path("nope")
    ctx.expect(["run", "-o", out, *set_args(FAST), "--resume"], [r"nope", r"--resume|no run directory"],
               absent=[out])


@case("resume_no_checkpoint")
def _(ctx):
    d = ctx.run_copy()
    for f in ("checkpoint.bin", "checkpoint.prev.bin"):
        os.remove(os.path.join(d, f))
    ctx.expect(["run", "-o", d, "--resume"], [r"no checkpoint", re.escape(d)], protect=[d])


@case("resume_empty_directory")
def _(ctx):
    d = ctx.path("empty")
    os.makedirs(d)
    ctx.expect(["run", "-o", d, "--resume"], [r"empty", r"config\.toml|checkpoint"], protect=[d])


@case("resume_changes_physics_set")
def _(ctx):
    d = ctx.run_copy()
    ctx.expect(["run", "-o", d, *set_args(fast(contact__k=2)), "--resume"], [r"contact\.k", r"--resume"], protect=[d])


@case("resume_changes_physics_config_file")
def _(ctx):
    d = ctx.run_copy()
    text = open(os.path.join(d, "config.toml")).read().replace("phi = 0.63900000000000001", "phi = 0.6")
    cfg = ctx.write("changed.toml", text)
    ctx.expect(["run", cfg, "-o", d, "--resume"], [r"system\.phi", r"--resume"], protect=[d, cfg])


@case("resume_corrupt_config_toml")
def _(ctx):
    d = ctx.run_copy()
    with open(os.path.join(d, "config.toml"), "a") as f:
        f.write("[system\n")
    ctx.expect(["run", "-o", d, "--resume"], [r"config\.toml:\d+", r"malformed"], protect=[d])


def break_checkpoints(d, fn):
    """Applies fn(bytes) -> bytes to checkpoint.bin and removes checkpoint.prev.bin (so nothing valid is left)."""
    p = os.path.join(d, "checkpoint.bin")
    jfcli.write_bytes(p, fn(jfcli.read_bytes(p)))
    os.remove(os.path.join(d, "checkpoint.prev.bin"))


def checkpoint_case(ctx, fn, patterns, both=False):
    d = ctx.run_copy()
    if both:  # damage both files the same way
        for f in ("checkpoint.bin", "checkpoint.prev.bin"):
            p = os.path.join(d, f)
            jfcli.write_bytes(p, fn(jfcli.read_bytes(p)))
    else:
        break_checkpoints(d, fn)
    ctx.expect(["run", "-o", d, "--resume"], [r"checkpoint", *patterns], protect=[d])


@case("checkpoint_truncated")
def _(ctx):
    checkpoint_case(ctx, lambda b: b[: len(b) // 2], [r"truncated"], both=True)


@case("checkpoint_truncated_inside_header")
def _(ctx):
    checkpoint_case(ctx, lambda b: b[:20], [r"shorter than the header|truncated"])


@case("checkpoint_empty_file")
def _(ctx):
    checkpoint_case(ctx, lambda b: b"", [r"truncated|empty|shorter"])


@case("checkpoint_padded")
def _(ctx):
    checkpoint_case(ctx, lambda b: b + b"\0" * 16, [r"padded|size"])


def flip(b, i):
    a = bytearray(b)
    a[i] ^= 0x01
    return bytes(a)


@case("checkpoint_flipped_byte_payload")
def _(ctx):
    # One bit of one byte in the middle of the particle data, in both checkpoint files.
    checkpoint_case(ctx, lambda b: flip(b, len(b) // 2), [r"checksum|corrupt"], both=True)


@case("checkpoint_flipped_byte_every_region")
def _(ctx):
    """One flipped byte at ~40 places spread over the whole file (magic, version, size and CRC fields, payload
    start to end): always refused. (Bytes 12..15, the reserved u32, are not checked by the format.)"""
    d0 = ctx.run_copy("pristine")
    good = jfcli.read_bytes(os.path.join(d0, "checkpoint.bin"))
    positions = sorted({0, 7, 8, 11, 16, 23, 24, 27, 28, 40} | {28 + k * (len(good) - 29) // 30 for k in range(31)})
    d = ctx.run_copy()
    os.remove(os.path.join(d, "checkpoint.prev.bin"))
    for i in positions:
        jfcli.write_bytes(os.path.join(d, "checkpoint.bin"), flip(good, i))
        before = len(ctx.problems)
        ctx.expect(["run", "-o", d, "--resume"], [r"checkpoint"], protect=[d], label=f"byte {i}")
        if len(ctx.problems) > before:  # it was accepted and rewrote the directory: start from a clean copy
            d = ctx.run_copy()
            os.remove(os.path.join(d, "checkpoint.prev.bin"))


@case("checkpoint_bad_magic")
def _(ctx):
    checkpoint_case(ctx, lambda b: b"NOTJAMFL" + b[8:], [r"magic|not a jamflow checkpoint"])


@case("checkpoint_newer_version")
def _(ctx):
    def patch(b):
        a = bytearray(b)
        a[8:12] = (jfcli.CHECKPOINT_VERSION + 1).to_bytes(4, "little")
        return bytes(a)

    checkpoint_case(ctx, patch, [r"newer", rf"version {jfcli.CHECKPOINT_VERSION + 1}"], both=True)


@case("checkpoint_version_zero")
def _(ctx):
    def patch(b):
        a = bytearray(b)
        a[8:12] = (0).to_bytes(4, "little")
        return bytes(a)

    checkpoint_case(ctx, patch, [r"version"])


@case("checkpoint_of_another_system")
def _(ctx):
    other = jfcli.read_bytes(os.path.join(ctx.fixture, "n600", "checkpoint.bin"))
    checkpoint_case(ctx, lambda b: other, [r"array length|system\.n|different"])


@case("checkpoint_resealed_bad_contents")
def _(ctx):
    """Checkpoints with a valid size and CRC but impossible contents (a neighbour index >= N, a neighbour count
    above the stride) must still be refused, not crash."""
    d0 = ctx.run_copy("pristine")
    good = jfcli.read_bytes(os.path.join(d0, "checkpoint.bin"))
    lay = jfcli.checkpoint_layout(good)

    def index_out_of_range(b):
        a = bytearray(b)
        i = lay["nl_index"] + 4 * (lay["nl_index_len"] // 2)
        a[i : i + 4] = (0xFFFFFFFF).to_bytes(4, "little")
        return jfcli.checkpoint_reseal(bytes(a))

    def count_above_stride(b):
        a = bytearray(b)
        a[lay["nl_count"] : lay["nl_count"] + 4] = (lay["stride"] + 1).to_bytes(4, "little")
        return jfcli.checkpoint_reseal(bytes(a))

    for label, fn, pat in (("neighbour index", index_out_of_range, r"index out of range"),
                           ("neighbour count", count_above_stride, r"count out of range")):
        d = ctx.run_copy()
        break_checkpoints(d, fn)
        ctx.expect(["run", "-o", d, "--resume"], [r"checkpoint", pat], protect=[d], label=label)


@case("checkpoint_resealed_length_overflow")
def _(ctx):
    """A CRC-valid checkpoint whose thermo-sample array length is 2^61 + n (length * 8 wraps around to n * 8):
    must be refused naming the checkpoint, not fail with a bare std::length_error / bad_alloc text. Also a length
    that does not wrap (2^60): refused as truncated."""
    d0 = ctx.run_copy("pristine")
    good = jfcli.read_bytes(os.path.join(d0, "checkpoint.bin"))
    lay = jfcli.checkpoint_layout(good)
    at = lay["nl_index"] + 4 * lay["nl_index_len"] + 8  # after the index array and start_strain: samples length
    (n,) = struct.unpack_from("<Q", good, at)
    for label, value in (("2^61 + n", n + (1 << 61)), ("2^60", 1 << 60)):
        def patch(b, value=value):
            a = bytearray(b)
            struct.pack_into("<Q", a, at, value)
            return jfcli.checkpoint_reseal(bytes(a))

        d = ctx.run_copy()
        break_checkpoints(d, patch)
        ctx.expect(["run", "-o", d, "--resume"], [r"checkpoint", r"unusable|truncated|length"], protect=[d],
                   label=label)


@case("resume_missing_thermo")
def _(ctx):
    # thermo.csv gone: resuming would write a file that does not start with the header (or one padded with
    # NUL bytes up to the length stored in the checkpoint). Must be refused.
    d = ctx.run_copy()
    os.remove(os.path.join(d, "thermo.csv"))
    out = ctx.expect(["run", "-o", d, "--resume", "--quiet"], [r"thermo\.csv"], protect=[d])
    t = os.path.join(d, "thermo.csv")
    if os.path.exists(t) and b"\0" in jfcli.read_bytes(t):
        nul = jfcli.read_bytes(t).count(b"\0")
        ctx.problems.append(f"thermo.csv recreated with {nul} NUL bytes")
    return out


@case("resume_truncated_thermo")
def _(ctx):
    d = ctx.run_copy()
    t = os.path.join(d, "thermo.csv")
    b = jfcli.read_bytes(t)
    jfcli.write_bytes(t, b[: len(b) // 2])
    ctx.expect(["run", "-o", d, "--resume", "--quiet"], [r"thermo\.csv"], protect=[d])


# A missing trajectory.h5 on --resume is the documented recovery path (the user moved a damaged file away): the
# run continues with a new trajectory file and a warning, so it is not a bad-input case.


@case("resume_corrupt_trajectory")
def _(ctx):
    d = ctx.run_copy()
    jfcli.write_bytes(os.path.join(d, "trajectory.h5"), b"\x89HDF\r\n\x1a\n" + b"\x00garbage" * 100)
    ctx.expect(["run", "-o", d, "--resume"], [r"trajectory\.h5", r"corrupt|cannot"], protect=[d])


# ---------------------------------------------------------------- --from
@case("from_missing_directory")
def _(ctx):
    out = ctx.path("out")
    ctx.expect(["run", "-o", out, *set_args(FAST), "--from", ctx.path("nope")], [r"nope"])
    if os.path.isdir(out) and os.listdir(out):
        ctx.problems.append(f"files created in {out}: {sorted(os.listdir(out))}")


@case("from_other_system")
def _(ctx):
    src = ctx.run_copy("src", source="n600")
    out = ctx.path("out")
    ctx.expect(["run", "-o", out, *set_args(FAST), "--from", src], [r"--from", r"differs"], protect=[src])
    if os.path.isdir(out) and os.listdir(out):
        ctx.problems.append(f"files created in {out}: {sorted(os.listdir(out))}")


@case("from_corrupt_checkpoint")
def _(ctx):
    src = ctx.run_copy("src")
    break_checkpoints(src, lambda b: flip(b, len(b) // 3))
    out = ctx.path("out")
    ctx.expect(["run", "-o", out, *set_args(FAST), "--from", src], [r"checkpoint", r"corrupt|checksum"],
               protect=[src])


# ---------------------------------------------------------------- study / analyze
def need_subcommand(ctx, name):
    # Both subcommands exist: a help text that no longer describes one is a failure, not a skip.
    ok, text = ctx.jf.has_subcommand(name)
    if not ok:
        ctx.problems.append(f"'jamflow {name} --help' does not describe a '{name}' subcommand")
    return text


STUDY_BASE = "[system]\nn = 500\n\n[run]\nwarmup_strain = 0.2\nstrain = 0.5\n\n"


@case("study_empty_grid")
def _(ctx):
    need_subcommand(ctx, "study")
    f = ctx.write("study.toml", STUDY_BASE + "[study]\nrates = []\n")
    out = ctx.path("out")
    ctx.expect(["study", f, "-o", out], [r"study\.toml:9", r"rates", r"empty|no points"], absent=[out])


@case("study_empty_sizes")
def _(ctx):
    need_subcommand(ctx, "study")
    f = ctx.write("study.toml", STUDY_BASE.replace("n = 500\n", "") + "[study]\nrates = [0.1]\nsizes = []\n")
    out = ctx.path("out")
    ctx.expect(["study", f, "-o", out], [r"study\.toml:\d+", r"sizes", r"empty|no points"], absent=[out])


@case("study_missing_file")
def _(ctx):
    need_subcommand(ctx, "study")
    out = ctx.path("out")
    ctx.expect(["study", ctx.path("nope.toml"), "-o", out], [r"nope\.toml"], absent=[out])


@case("study_bad_point_config")
def _(ctx):
    need_subcommand(ctx, "study")
    f = ctx.write("study.toml", STUDY_BASE + "[study]\nrates = [0.1, -1]\n")
    out = ctx.path("out")
    ctx.expect(["study", f, "-o", out], [r"rates", r"-1", r"> 0"], absent=[out])


def analyze_args(help_text, run_dir):
    """`jamflow analyze RUN_DIR` (+ -o RUN_DIR/analysis when the help marks an output option REQUIRED)."""
    args = ["analyze", run_dir]
    for line in help_text.splitlines():
        if re.search(r"-o,--output|--output", line) and "REQUIRED" in line:
            args += ["-o", os.path.join(run_dir, "analysis")]
    return args


@case("analyze_missing_trajectory")
def _(ctx):
    text = need_subcommand(ctx, "analyze")
    d = ctx.run_copy()
    os.remove(os.path.join(d, "trajectory.h5"))
    ctx.expect(analyze_args(text, d), [r"trajectory\.h5", r"missing|cannot|no such"], protect=[d])


@case("analyze_corrupt_trajectory")
def _(ctx):
    text = need_subcommand(ctx, "analyze")
    d = ctx.run_copy()
    jfcli.write_bytes(os.path.join(d, "trajectory.h5"), b"this is not an HDF5 file\n" * 40)
    ctx.expect(analyze_args(text, d), [r"trajectory\.h5", r"corrupt|not an HDF5|cannot"], protect=[d])


@case("analyze_truncated_trajectory")
def _(ctx):
    text = need_subcommand(ctx, "analyze")
    d = ctx.run_copy()
    t = os.path.join(d, "trajectory.h5")
    b = jfcli.read_bytes(t)
    jfcli.write_bytes(t, b[: len(b) // 2])
    ctx.expect(analyze_args(text, d), [r"trajectory\.h5", r"corrupt|truncated|cannot"], protect=[d])


@case("analyze_missing_directory")
def _(ctx):
    text = need_subcommand(ctx, "analyze")
    d = ctx.path("nope")
    ctx.expect(analyze_args(text, d), [r"nope"], absent=[d])


# ---------------------------------------------------------------- driver
def run_case(jf, work, name):
    ctx = Ctx(jf, work, name)
    try:
        CASES[name](ctx)
    except Skip as e:
        return "skip", str(e), ctx
    if ctx.problems:
        return "fail", "; ".join(ctx.problems), ctx
    shutil.rmtree(ctx.dir, ignore_errors=True)
    return "pass", f"{ctx.subchecks} invocation(s)", ctx


def main():
    jf, work, rest = jfcli.main_args()
    if rest == ["--list"]:
        print("\n".join(CASES))
        return 0
    names = rest or list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        print(f"unknown case(s): {unknown}", file=sys.stderr)
        return 2
    rep = jfcli.Report(f"bad-input catalogue ({len(names)} cases)")
    invocations = 0
    for n in names:
        status, detail, ctx = run_case(jf, work, n)
        invocations += ctx.subchecks
        {"pass": rep.ok, "fail": rep.fail, "skip": rep.skip}[status](n, detail)
    print(f"jamflow invocations: {invocations}")
    return rep.finish()


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Run-time dispatch of the portable build (cmake/JamflowIsa.cmake, README "Install").

  python3 test_dispatch.py JAMFLOW_BIN WORK_DIR "x86-64-v2;x86-64-v3;x86-64-v4"
The third argument is the build's JAMFLOW_PORTABLE_LEVELS (the baseline first).
- `jamflow --version` names the library copy of the widest level this CPU supports, judged from /proc/cpuinfo
  with the x86-64 psABI's feature lists (not from the loader; only LZCNT, which some virtual machines do not
  list, is taken from the loader's own report when every other x86-64-v3 feature is listed), loaded from lib/glibc-hwcaps/<level>/ (the
  baseline from lib/).
- Each narrower copy is forced in turn by masking a feature of the levels above it in GLIBC_TUNABLES
  (glibc.cpu.hwcaps=-AVX512F, ...); the baseline also by LD_LIBRARY_PATH naming a folder that holds only the
  baseline copy. --version names the forced copy.
- A short run (N = 500, 350 steps) with every copy: thermo.csv has the same rows and columns as the widest copy's
  and every value agrees within 1e-8 of its column's largest magnitude (or one unit of the printed last digit),
  the tolerance docs/model.md states for the copies (measured: within 2e-11).
"""

import csv
import math
import os
import re
import subprocess
import sys

import jfcli
from jfcli import fast, set_args

# x86-64 psABI micro-architecture levels as /proc/cpuinfo spells the features (lzcnt is "abm").
V2 = {"cx16", "lahf_lm", "popcnt", "pni", "sse4_1", "sse4_2", "ssse3"}
V3 = V2 | {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe", "xsave"}
V4 = V3 | {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}
NEEDS = {"x86-64": set(), "x86-64-v2": V2, "x86-64-v3": V3, "x86-64-v4": V4}
# The glibc.cpu.hwcaps feature whose absence rules a level out.
KEY_FEATURE = {"x86-64-v2": "SSE4_2", "x86-64-v3": "AVX2", "x86-64-v4": "AVX512F"}
CFG = fast(output__snapshot_every=0, output__checkpoint_every=0)
RTOL = 1e-8
LIBRARY = re.compile(r"^library: .* \((\S+) copy of a portable build: (.*)\)$", re.M)


def cpu_flags():
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    return set()


def loader_supported():
    """The levels the dynamic loader itself finds supported ("ld.so --help"), or None where it does not say."""
    for ld in ("/lib64/ld-linux-x86-64.so.2", "/lib/x86_64-linux-gnu/ld-linux-x86-64.so.2"):
        try:
            out = subprocess.run([ld, "--help"], capture_output=True, text=True, timeout=30).stdout
        except (OSError, subprocess.SubprocessError):
            continue
        found = re.findall(r"^\s+(x86-64-v\d) \(supported", out, re.M)
        if "glibc-hwcaps" in out:
            return set(found)
    return None


def with_hidden_lzcnt(flags):
    """Some virtual machines run CPUs with LZCNT but do not list it ("abm") in /proc/cpuinfo; glibc reads
    CPUID instead. Only that one flag is taken from the loader, and only when every other x86-64-v3 feature is
    listed: the levels are still judged from the feature lists, so a copy loaded for a level the listed
    features rule out fails the test."""
    if "abm" in flags or not (V3 - {"abm"}) <= flags:
        return flags
    by_loader = loader_supported()
    if by_loader is not None and "x86-64-v3" in by_loader:
        print("note: /proc/cpuinfo does not list abm (LZCNT); the loader (ld.so --help) finds x86-64-v3 "
              "supported, so LZCNT is taken as present", flush=True)
        return flags | {"abm"}
    return flags


def loaded(jf, env):
    rc, out, err = jf.run("--version", env=env, timeout=60)
    m = LIBRARY.search(out + err)
    return (m.group(1), m.group(2)) if rc == 0 and m else (None, (out + err).strip())


def compare_thermo(ref_path, got_path):
    with open(ref_path) as f:
        ref = list(csv.reader(f))
    with open(got_path) as f:
        got = list(csv.reader(f))
    if ref[0] != got[0]:
        return [f"columns differ: {ref[0]} vs {got[0]}"], 0.0
    if len(ref) != len(got):
        return [f"{len(ref) - 1} vs {len(got) - 1} rows"], 0.0
    problems, worst = [], 0.0
    for j, name in enumerate(ref[0]):
        col = [float(r[j]) for r in ref[1:] if not math.isnan(float(r[j]))]
        scale = max((abs(x) for x in col), default=0.0)
        for i, (a, b) in enumerate(zip(ref[1:], got[1:])):
            x, y = float(a[j]), float(b[j])
            if math.isnan(x) or math.isnan(y):
                if math.isnan(x) != math.isnan(y):
                    problems.append(f"row {i + 1} {name}: {a[j]} vs {b[j]}")
                continue
            tol = max(RTOL * scale, jfcli.printed_unit(a[j]), jfcli.printed_unit(b[j]))
            if abs(x - y) > tol:
                problems.append(f"row {i + 1} {name}: {a[j]} vs {b[j]} (tolerance {tol:.2g})")
            elif scale > 0:
                worst = max(worst, abs(x - y) / scale)
    return problems[:5], worst


def main():
    jf, work, rest = jfcli.main_args()
    levels = [l for l in rest[0].split(";") if l] if rest else []
    work = jfcli.fresh_dir(os.path.join(work, "dispatch"))
    rep = jfcli.Report("dispatch")
    flags = with_hidden_lzcnt(cpu_flags())
    if not levels or not flags:
        print("SKIP: no levels given or no CPU flags in /proc/cpuinfo", flush=True)
        return jfcli.SKIP
    if not NEEDS.get(levels[0], set()) <= flags:
        print(f"SKIP: this CPU lacks the baseline {levels[0]}", flush=True)
        return jfcli.SKIP
    supported = [l for l in levels if NEEDS[l] <= flags]
    widest = supported[-1]
    print(f"levels built: {', '.join(levels)}; this CPU (/proc/cpuinfo) supports: {', '.join(supported)}", flush=True)

    base_env = {k: v for k, v in os.environ.items() if k not in ("GLIBC_TUNABLES", "LD_LIBRARY_PATH")}
    level, where = loaded(jf, base_env)
    if level is None:
        rep.fail("widest", f"no 'library: ... copy of a portable build' line in --version: {where}")
        return rep.finish()
    if widest == levels[0]:
        expect_dir, right_dir = "the library folder", "glibc-hwcaps" not in where
    else:
        expect_dir = f"glibc-hwcaps/{widest}"
        right_dir = os.path.dirname(where).endswith(expect_dir)
    if level == widest and right_dir:
        rep.ok("widest", f"{level} from {where}")
    else:
        rep.fail("widest", f"expected the {widest} copy from {expect_dir}, loaded {level} from {where}")
    lib_dir = os.path.dirname(where)
    if widest != levels[0]:
        lib_dir = os.path.dirname(os.path.dirname(lib_dir))  # .../lib/glibc-hwcaps/<level> -> .../lib

    # Every copy this CPU runs: the environment that selects it.
    cases = [(widest, "default", base_env)]
    for i, l in enumerate(supported[:-1]):
        masked = ",".join("-" + KEY_FEATURE[h] for h in levels[i + 1:] if h in KEY_FEATURE)
        cases.append((l, f"GLIBC_TUNABLES=glibc.cpu.hwcaps={masked}",
                      {**base_env, "GLIBC_TUNABLES": f"glibc.cpu.hwcaps={masked}"}))
    if widest != levels[0]:
        only_base = jfcli.fresh_dir(os.path.join(work, "baseline-only"))
        name = os.path.basename(where)
        os.symlink(os.path.join(lib_dir, name), os.path.join(only_base, name))
        cases.append((levels[0], "LD_LIBRARY_PATH=<folder with the baseline copy only>",
                      {**base_env, "LD_LIBRARY_PATH": only_base}))

    ref = None
    for want, how, env in cases:
        got, path = loaded(jf, env)
        tag = f"{want} ({how})"
        if got != want:
            rep.fail(f"select {tag}", f"loaded {got} from {path}")
            continue
        if want != widest:
            rep.ok(f"select {tag}", f"--version: {got} from {path}")
        d = os.path.join(work, f"run-{len(os.listdir(work))}")
        rc, _, err = jf.run("run", "-o", d, *set_args(CFG), "--threads", 1, "--quiet", env=env, timeout=120)
        if rc != 0:
            rep.fail(f"run {tag}", f"{jfcli.signal_name(rc)}: {err.strip()}")
            continue
        if ref is None:
            ref = os.path.join(d, "thermo.csv")
            continue
        problems, worst = compare_thermo(ref, os.path.join(d, "thermo.csv"))
        rep.check(f"thermo.csv {tag} vs {widest}", problems,
                  f"largest difference {worst:.1e} of the column's magnitude (tolerance {RTOL:g})")
    return rep.finish()


if __name__ == "__main__":
    raise SystemExit(main())

#!/usr/bin/env python3
"""`cmake --install` of this build and a project that uses the installed package (tests/install/CMakeLists.txt).

  python3 test_install.py CMAKE BUILD_DIR CONSUMER_SRC WORK_DIR GENERATOR CXX EXPECT
EXPECT is the x86-64 level this machine loads in a portable build (e.g. x86-64-v4), or "host-tuned".
Checks: the prefix holds bin/jamflow, share/jamflow/scripts/figures.py, the headers under include/jamflow/,
lib/cmake/jamflow/ with the config and version files and (portable) libjamflow.so.0 in lib/ and
lib/glibc-hwcaps/<level>/; the installed jamflow's
--version names the version, a commit and (portable) the library copy of level EXPECT from the prefix; the
consumer project configures with find_package(jamflow), builds, runs and prints "jamflow consumer: ok".
"""

import glob
import os
import re
import shutil
import subprocess
import sys


def run(cmd, what, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, errors="replace", timeout=300, **kw)
    if p.returncode != 0:
        print(f"FAIL {what}: exit {p.returncode}: {' '.join(cmd)}\n{p.stdout}\n{p.stderr}", flush=True)
        sys.exit(1)
    print(f"PASS {what}", flush=True)
    return p.stdout + p.stderr


def main():
    cmake, build, consumer, work, generator, cxx, expect = sys.argv[1:8]
    work = os.path.join(os.path.abspath(work), "find_package")
    if os.path.exists(work):
        shutil.rmtree(work)
    prefix = os.path.join(work, "prefix")
    run([cmake, "--install", build, "--prefix", prefix], "cmake --install")

    problems = []
    for rel in ("bin/jamflow", "include/jamflow/system.hpp", "include/jamflow/box.hpp",
                "include/jamflow/analysis/on_the_fly.hpp", "include/jamflow/study/study.hpp",
                "include/jamflow/build_info.hpp", "share/jamflow/scripts/figures.py"):
        if not os.path.isfile(os.path.join(prefix, rel)):
            problems.append(f"{rel} missing")
    configs = glob.glob(os.path.join(prefix, "lib*", "**", "cmake", "jamflow", "jamflowConfig.cmake"), recursive=True)
    if not configs:
        problems.append("lib/cmake/jamflow/jamflowConfig.cmake missing")
    elif not os.path.isfile(os.path.join(os.path.dirname(configs[0]), "jamflowConfigVersion.cmake")):
        problems.append("jamflowConfigVersion.cmake missing")
    portable = expect != "host-tuned"
    if portable:
        libs = glob.glob(os.path.join(prefix, "lib*", "**", "libjamflow.so.0"), recursive=True)
        rel_libs = sorted(os.path.relpath(p, prefix) for p in libs)
        if not any("glibc-hwcaps" not in p for p in rel_libs):
            problems.append(f"no baseline libjamflow.so.0 in lib/ (found {rel_libs})")
        if not any(f"glibc-hwcaps/{l}/" in p for p in rel_libs for l in ("x86-64-v3", "x86-64-v4")):
            problems.append(f"no libjamflow.so.0 in lib/glibc-hwcaps/<level>/ (found {rel_libs})")
        print(f"installed library copies: {', '.join(rel_libs)}", flush=True)
    if problems:
        print("FAIL layout: " + "; ".join(problems), flush=True)
        return 1
    print("PASS layout", flush=True)

    def check_library_line(text, what):
        line = next((l for l in text.splitlines() if l.startswith("library: ")), "")
        if not line:
            return [f"{what}: no 'library:' line in {text!r}"]
        if portable:
            if f"({expect} copy of a portable build: " not in line:
                return [f"{what}: expected the {expect} copy, got {line!r}"]
            loaded = line.rsplit(": ", 1)[1].rstrip(")")
            if not os.path.realpath(loaded).startswith(os.path.realpath(prefix) + os.sep):
                return [f"{what}: the library was loaded from {loaded}, not from the prefix {prefix}"]
        elif "host-tuned build" not in line:
            return [f"{what}: expected a host-tuned build, got {line!r}"]
        return []

    out = run([os.path.join(prefix, "bin", "jamflow"), "--version"], "installed jamflow --version")
    print(out.strip(), flush=True)
    problems = []
    if not re.search(r"^jamflow \d+\.\d+\.\d+ \(commit ([0-9a-f]{4,}(-dirty)?|unknown)\)$", out, re.M):
        problems.append(f"--version: no 'jamflow X.Y.Z (commit ...)' line in {out!r}")
    problems += check_library_line(out, "installed jamflow")

    cbuild = os.path.join(work, "consumer-build")
    run([cmake, "-S", consumer, "-B", cbuild, "-G", generator, f"-DCMAKE_CXX_COMPILER={cxx}",
         "-DCMAKE_BUILD_TYPE=Release", f"-DCMAKE_PREFIX_PATH={prefix}"], "consumer: configure (find_package)")
    run([cmake, "--build", cbuild], "consumer: build")
    out = run([os.path.join(cbuild, "jamflow_consumer")], "consumer: run")
    print(out.strip(), flush=True)
    if not out.startswith("jamflow consumer: ok"):
        problems.append(f"consumer output: {out!r}")
    problems += check_library_line(out, "consumer")
    if problems:
        print("FAIL " + "; ".join(problems), flush=True)
        return 1
    print("install: all checks passed", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

#!/usr/bin/env python3
"""Compare two summary.json files (jamflow vs reference) on S, P, T (and z).

Criterion (docs/validation.md): |a - b| <= 3 * sqrt(err_a^2 + err_b^2) + 0.02 * |b| for S, P and T; a missing
value or error estimate (null, NaN) of S, P or T fails. z is shown, not checked.
usage: compare.py LABEL A/summary.json B/summary.json [LABEL A B ...]  -> markdown table rows; exit 1 on failure.
"""
import json
import math
import sys


def row(label, a_path, b_path):
    a = json.load(open(a_path))
    b = json.load(open(b_path))
    cells, ok = [], True
    for key in ("S", "P", "T", "z"):
        va, vb = a.get(key) or {}, b.get(key) or {}
        ma, ea, mb, eb = va.get("mean"), va.get("err"), vb.get("mean"), vb.get("err")
        if key == "z" and (ma is None or mb is None):
            cells.append("-")  # z is reported, not a limit (LAMMPS's summary may lack it)
            continue
        if None in (ma, ea, mb, eb) or not all(map(math.isfinite, (ma, ea, mb, eb))) or mb == 0:
            # A missing value or error estimate is a missed limit, not a pass.
            ok &= key == "z"
            cells.append(f"{ma} ± {ea} vs {mb} ± {eb} (FAIL: no value or error estimate)")
            continue
        tol = 3 * math.hypot(ea, eb) + 0.02 * abs(mb)
        good = abs(ma - mb) <= tol
        if key != "z":
            ok &= good
        cells.append(f"{ma:.5g} ± {ea:.2g} vs {mb:.5g} ± {eb:.2g} ({100 * (ma - mb) / mb:+.2f}%, {'ok' if good else 'FAIL'})")
    print(f"| {label} | " + " | ".join(cells) + " |")
    return ok


def main(argv):
    args = argv[1:]
    if len(args) % 3 != 0 or not args:
        print(__doc__, file=sys.stderr)
        return 2
    print("| case | S | P | T | z |\n|---|---|---|---|---|")
    ok = True
    for k in range(0, len(args), 3):
        ok &= row(*args[k:k + 3])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))

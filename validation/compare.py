#!/usr/bin/env python3
"""Compare two summary.json files (jamflow vs reference) on S, P, T (and z).

Criterion (docs/validation.md): |a - b| <= 3 * sqrt(err_a^2 + err_b^2) + 0.02 * |b|.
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
        if key not in a or key not in b:
            continue
        ma, ea = a[key]["mean"], a[key]["err"] or 0.0
        mb, eb = b[key]["mean"], b[key]["err"] or 0.0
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

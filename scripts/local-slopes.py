#!/usr/bin/env python3
"""Local power-law slopes d ln y / d ln rate between neighbouring rates, per size, from a study's summary.csv.

    python3 scripts/local-slopes.py DIR/summary.csv S P T D_y xi_k

Ordered points (ordered = 1) and missing values are skipped; seeds at the same (N, rate) are averaged first
(error sqrt(sum err^2)/k). Errors are propagated from the point errors (columns <q>_err) where present, as
independent."""
import csv
import math
import sys


def main():
    if len(sys.argv) < 3:
        sys.exit("usage: local-slopes.py summary.csv QUANTITY [QUANTITY ...]")
    rows = list(csv.DictReader(open(sys.argv[1])))

    def num(r, k):
        try:
            v = float(r.get(k, "nan"))
        except ValueError:
            return math.nan
        return v

    for q in sys.argv[2:]:
        print(f"# {q}: local slope between neighbouring rates (rate_hi -> rate_lo)")
        for n in sorted({int(r["N"]) for r in rows}):
            by_rate = {}
            for r in rows:
                if int(r["N"]) == n and num(r, "ordered") != 1 and num(r, q) > 0:
                    by_rate.setdefault(num(r, "rate"), []).append((num(r, q), num(r, q + "_err")))
            pts = []
            for rate, vals in sorted(by_rate.items(), reverse=True):
                k = len(vals)
                errs = [e for _, e in vals if e > 0]
                pts.append((rate, sum(v for v, _ in vals) / k,
                            math.sqrt(sum(e * e for e in errs)) / k if len(errs) == k else math.nan))
            out = []
            for (x1, y1, e1), (x2, y2, e2) in zip(pts, pts[1:]):
                d = math.log(x1 / x2)
                s = math.log(y1 / y2) / d
                err = math.hypot(e1 / y1 if e1 > 0 else 0, e2 / y2 if e2 > 0 else 0) / d
                out.append(f"{x1:g}->{x2:g}: {s:.3f}" + (f"+-{err:.3f}" if err > 0 else ""))
            print(f"N = {n}: " + ", ".join(out))


if __name__ == "__main__":
    main()

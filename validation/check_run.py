#!/usr/bin/env python3
"""The limits of one jamflow run's summary.json that need no reference (docs/validation.md):
energy balance within 0.5 % of 1, and the velocity profile's largest deviation from linear below 0.02.

usage: check_run.py RUN_DIR [RUN_DIR ...]  -> one markdown row each; exit 1 when any limit is missed (a missing
value is a miss).
"""
import json
import math
import sys


def check(d):
    s = json.load(open(d + "/summary.json"))
    b, dev = s.get("energy_balance"), s.get("max_profile_deviation")
    ok = (isinstance(b, (int, float)) and isinstance(dev, (int, float)) and math.isfinite(b) and math.isfinite(dev)
          and abs(b - 1) <= 0.005 and dev < 0.02)
    speed = s.get("ns_per_particle_step")
    print(f"| {d.rstrip('/').rsplit('/', 1)[-1]} | balance {b} | profile dev {dev} | "
          f"{speed if speed is None else round(speed, 1)} ns/particle-step | {'ok' if ok else 'FAIL'} |")
    return ok


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    results = [check(d) for d in sys.argv[1:]]
    sys.exit(0 if all(results) else 1)

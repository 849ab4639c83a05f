#!/bin/bash
# Independent LAMMPS reference for jamflow (sheared frictionless spheres).
# usage: validation/run_lammps.sh -N 4000 --phi 0.639 --rate 1e-2 --dt 0.02 \
#            --warmup 2 --strain 4 --np 2 --seed 1 [--every 0.01] [--relax-steps 4000] [--msd]
#            [--law hooke|hertz] [--write-restart FILE | --from-restart FILE] -o OUTDIR
# Writes OUTDIR/log.lammps, OUTDIR/screen.txt and OUTDIR/summary.json.
# --msd: also OUTDIR/msd.txt and D_y, D_z in summary.json (validation/lammps_diffusion.py).
# --write-restart: a restart file of the state after the warm-up; --from-restart: continue from one (no
# creation, relaxation or ramp; -N and --phi must be the file's).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
RELAX=4000; N=4000; PHI=0.639; RATE=1e-2; DT=0.02; WARMUP=2; STRAIN=4; NP=2; SEED=1; EVERY=0.01; OUT=""; MSD=0
RESTART_FILE=none; SAVE_RESTART=0; FROM_RESTART=0; LAW=hooke
LMP="${LMP:-lmp}"; PY="${PYTHON:-/usr/bin/python3}"
usage() { sed -n '2,10p' "$0"; exit 1; }
while [ $# -gt 0 ]; do
  case "$1" in
    -N|--N) N="$2"; shift 2;;
    --phi) PHI="$2"; shift 2;;
    --rate) RATE="$2"; shift 2;;
    --dt) DT="$2"; shift 2;;
    --warmup) WARMUP="$2"; shift 2;;
    --strain) STRAIN="$2"; shift 2;;
    --np) NP="$2"; shift 2;;
    --seed) SEED="$2"; shift 2;;
    --every) EVERY="$2"; shift 2;;
    --relax-steps) RELAX="$2"; shift 2;;
    --msd) MSD=1; shift;;
    --law) LAW="$2"; shift 2;;
    --write-restart) RESTART_FILE="$(realpath -m "$2")"; SAVE_RESTART=1; shift 2;;
    --from-restart) RESTART_FILE="$(realpath -m "$2")"; FROM_RESTART=1; shift 2;;
    -o|--out) OUT="$2"; shift 2;;
    -h|--help) usage;;
    *) echo "unknown option $1" >&2; usage;;
  esac
done
[ -n "$OUT" ] || usage
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"

MPI=()
if [ "$NP" -gt 1 ] || [ "$(id -u)" = 0 ]; then
  MPI=(mpirun -np "$NP")
  [ "$(id -u)" = 0 ] && MPI+=(--allow-run-as-root)
  # oversubscribe only if more ranks than cores were asked for
  [ "$NP" -gt "$(nproc)" ] && MPI+=(--oversubscribe)
fi

t0=$(date +%s.%N)
( cd "$OUT" && "${MPI[@]}" "$LMP" -in "$HERE/lammps_shear.in" -log "$OUT/log.lammps" \
    -screen "$OUT/screen.txt" -nocite \
    -var N "$N" -var phi "$PHI" -var rate "$RATE" -var dt "$DT" \
    -var warmup "$WARMUP" -var strain "$STRAIN" -var seed "$SEED" \
    -var thermo_every_strain "$EVERY" -var relax_steps "$RELAX" -var msd "$MSD" \
    -var law "$LAW" -var restart_file "$RESTART_FILE" -var save_restart "$SAVE_RESTART" -var from_restart "$FROM_RESTART" )
t1=$(date +%s.%N)
WALL=$(echo "$t1 - $t0" | bc -l)

"$PY" "$HERE/lammps_summary.py" "$OUT/log.lammps" -o "$OUT/summary.json" --wall-seconds "$WALL"
if [ "$MSD" = 1 ]; then
  "$PY" "$HERE/lammps_diffusion.py" "$OUT/msd.txt" --log "$OUT/log.lammps" --summary "$OUT/summary.json"
fi

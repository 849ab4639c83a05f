# Shared by the bench scripts (sourced): the state point they all time.
#   sheared_start BUILD N DIR   a short γ̇ = 1e-2 start at N (kept in DIR: made once, reused)
#   STEADY_ARGS                 the measured run's settings, continued (--from) from that start: steady shear
#                               at γ̇ = 1e-3, dt = 0.02, no warm-up, no snapshots or checkpoints (add run.strain)
#   summary_value DIR KEY       a member of DIR/summary.json
sheared_start() {
  [ -f "$3/checkpoint.bin" ] && return 0
  "$1/jamflow" run -o "$3" --force --quiet --threads 2 --set system.n="$2" --set shear.rate=1e-2 \
    --set run.warmup_strain=0.05 --set run.strain=0 --set output.snapshot_every=0 --set output.checkpoint_every=0
}
STEADY_ARGS=(--set shear.rate=1e-3 --set run.dt=0.02 --set run.warmup_strain=0
             --set output.snapshot_every=0 --set output.checkpoint_every=0)
summary_value() { python3 -c "import json; print(json.load(open('$1/summary.json'))['$2'])"; }

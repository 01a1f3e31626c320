#!/usr/bin/env bash
# The longest schedule run on the CPU (docs/sim_to_real.md, ninth sitting): experiment=quickstart_window
# trained 6,400 steps, then twice 6,400 more from the previous stage's weights (`init_weights`) with a
# fresh warm-up and cosine at half the quickstart's learning rate, then `real_report` on the shared real
# samples and the short-recording validation town. About 3 h alone on 2 cores (50-75 min a stage).
#   sweeps/window_19200.sh [SEED]     (the measured run: seed 1, its stages seeded 1, 1, 2)
# Stage folders: outputs/window_19200/s<SEED>/stage{1,2,3}; the report goes to outputs/real_report/runs/.
# A stage whose last.ckpt exists is skipped, so a stopped chain resumes at its next stage. The real
# samples come from real_report's paths.data_root (../shared/data/real, or TRAILTR_DATA_ROOT).
set -euo pipefail
cd "$(dirname "$0")/.."
seed="${1:-1}"
root="outputs/window_19200/s${seed}"
# WINDOW_STAGE_OVERRIDES replaces the stage length, e.g. for a smoke run of the chain.
steps="${WINDOW_STAGE_OVERRIDES:-trainer.max_epochs=32 trainer.check_val_every_n_epoch=16}"
continue_from() {  # stage folder, previous stage folder, data seed
  python -m trailtr_pl.train experiment=quickstart_window ${steps} seed="$3" hydra.run.dir="$1" \
    init_weights="$2/checkpoints/last.ckpt" module.lr=5.0e-4 module.warmup_steps=50
}
[[ -f "${root}/stage1/checkpoints/last.ckpt" ]] || \
  python -m trailtr_pl.train experiment=quickstart_window ${steps} seed="${seed}" hydra.run.dir="${root}/stage1"
[[ -f "${root}/stage2/checkpoints/last.ckpt" ]] || continue_from "${root}/stage2" "${root}/stage1" "${seed}"
[[ -f "${root}/stage3/checkpoints/last.ckpt" ]] || continue_from "${root}/stage3" "${root}/stage2" "$((seed + 1))"
short_val=$(ls -dt outputs/cache/sim_organic_short-val-* 2>/dev/null | head -1 || true)  # the newest cache of that split; none yet: empty
if [[ -z "${short_val}" ]]; then
  python -m trailtr_pl.prepare dataset=sim_organic_short
  short_val=$(ls -dt outputs/cache/sim_organic_short-val-* | head -1)
fi
python -m trailtr_pl.real_report ckpt="${root}/stage3/checkpoints/last.ckpt" \
  "datasets=[av2,commonroad,${short_val}]"
echo "checkpoints in ${root}/stage{1,2,3}/checkpoints"

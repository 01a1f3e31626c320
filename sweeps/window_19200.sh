#!/usr/bin/env bash
# The longest schedule run on the CPU (docs/sim_to_real.md, ninth and tenth sittings): experiment=quickstart_window
# trained 6,400 steps, then twice 6,400 more from the previous stage's weights (`init_weights`) with a
# fresh warm-up and cosine at half the quickstart's learning rate, then `real_report` on the shared real
# samples and the short-recording validation town. About 3 h alone on 2 cores (50-75 min a stage).
#   sweeps/window_19200.sh [SEED] [DATASET]   (the measured runs: seeds 1 and 0, their stages seeded S, S, S+1)
# DATASET (a conf/dataset preset) replaces the recipe's training towns, e.g. sim_organic_plus_wide_scenes.
# Stage folders: outputs/window_19200/s<SEED>/stage{1,2,3}, or outputs/window_19200/<DATASET>_s<SEED>/...
# with a DATASET; the report goes to outputs/real_report/runs/.
# WINDOW_STAGES=N (1, 2 or 3; default 3) stops after stage N and reports on it: a long chain run over
# several sittings, each measuring where it got to.
# With all three stages the script also writes the element-wise mean of the stage-2 and stage-3 weights to
# <stage folders>/mean_stage2_3.ckpt and reports it with stage 3 beside it (`reference_ckpt`): the rule of
# docs/sim_to_real.md, "Averaging the last two stages' weights" (it lifted AV2's map F1 on the scene towns
# and lowered both maps on the plain towns' third seed).
# WINDOW_STAGES=soup runs the three stages, then two fourth stages from stage 3 (data seed S+2): `stage4` on
# the chain's own towns and `stage4_<OTHER>` on another training set (WINDOW_SOUP_DATASET; default
# sim_organic_plus_wide_scenes, or sim_organic_plus_wide for a chain on the scene towns), and reports the
# element-wise mean of the two (<stage folders>/soup_stage4.ckpt) with stage 3 beside it: the rule of
# docs/sim_to_real.md, "Two fourth stages on two training sets, averaged".
# WINDOW_EXPERIMENT=NAME trains another experiment on the same schedule (default quickstart_window), e.g.
# quickstart_coverage; its stage folders are outputs/window_19200/NAME_[DATASET_]s<SEED>/.
# Resumable: a stage with metrics.json (train writes it at the end of a finished run) is skipped; a stage
# with only checkpoints/last.ckpt was stopped part-way and resumes from it (`ckpt_path=last`: weights,
# optimiser, schedule and step). The real samples come from real_report's paths.data_root
# (../shared/data/real, or TRAILTR_DATA_ROOT).
set -euo pipefail
cd "$(dirname "$0")/.."
seed="${1:-1}"
dataset="${2:-}"
last_stage="${WINDOW_STAGES:-3}"
experiment="${WINDOW_EXPERIMENT:-quickstart_window}"
if [[ ! "${last_stage}" =~ ^([123]|soup)$ ]]; then
  echo "[window_19200] WINDOW_STAGES must be 1, 2, 3 or soup, got '${last_stage}'" >&2
  exit 2
fi
if [[ ! -f "conf/experiment/${experiment}.yaml" ]]; then
  echo "[window_19200] WINDOW_EXPERIMENT: no conf/experiment/${experiment}.yaml" >&2
  exit 2
fi
declare -a data=()
tag=""
if [[ "${experiment}" != quickstart_window ]]; then tag="${experiment}_"; fi
if [[ -n "${dataset}" ]]; then
  data=(dataset="${dataset}")
  tag="${tag}${dataset}_"
fi
root="outputs/window_19200/${tag}s${seed}"
soup=""
if [[ "${last_stage}" == soup ]]; then
  last_stage=3
  soup="${WINDOW_SOUP_DATASET:-}"
  if [[ -z "${soup}" && "${dataset}" == sim_organic_plus_wide_scenes ]]; then soup=sim_organic_plus_wide; fi
  if [[ -z "${soup}" ]]; then soup=sim_organic_plus_wide_scenes; fi
  if [[ ! -f "conf/dataset/${soup}.yaml" ]]; then
    echo "[window_19200] WINDOW_SOUP_DATASET: no conf/dataset/${soup}.yaml" >&2
    exit 2
  fi
fi
# WINDOW_STAGE_OVERRIDES replaces the stage length, e.g. for a smoke run of the chain.
steps="${WINDOW_STAGE_OVERRIDES:-trainer.max_epochs=32 trainer.check_val_every_n_epoch=16}"

run_stage() {  # stage folder, previous stage folder ("" for the first stage), data seed[, dataset preset]
  local folder="$1" previous="$2" data_seed="$3"
  local -a start=() rate=() towns=("${data[@]}")
  if [[ -n "${4:-}" ]]; then towns=(dataset="$4"); fi
  if [[ -f "${folder}/metrics.json" ]]; then
    echo "[window_19200] ${folder}: finished earlier, skipped"
    return
  fi
  if [[ -n "${previous}" ]]; then
    rate=(module.lr=5.0e-4 module.warmup_steps=50)
    start=(init_weights="${previous}/checkpoints/last.ckpt")
  fi
  if [[ -f "${folder}/checkpoints/last.ckpt" ]]; then
    echo "[window_19200] ${folder}: stopped part-way, resuming from its last.ckpt"
    start=(ckpt_path=last)  # the stage's own weights and schedule; init_weights may not come with it
  fi
  # shellcheck disable=SC2086  # ${steps} is a list of overrides
  python -m trailtr_pl.train experiment="${experiment}" "${towns[@]}" ${steps} seed="${data_seed}" \
    hydra.run.dir="${folder}" "${rate[@]}" "${start[@]}"
}

run_stage "${root}/stage1" "" "${seed}"
if (( last_stage >= 2 )); then run_stage "${root}/stage2" "${root}/stage1" "${seed}"; fi
if (( last_stage >= 3 )); then run_stage "${root}/stage3" "${root}/stage2" "$((seed + 1))"; fi
if [[ -n "${soup}" ]]; then
  run_stage "${root}/stage4" "${root}/stage3" "$((seed + 2))"
  run_stage "${root}/stage4_${soup}" "${root}/stage3" "$((seed + 2))" "${soup}"
fi
# The short-recording validation town's cache folder as prepare names it for the preset's own settings
# (not the newest sim_organic_short-val-* folder: a run with other window lengths leaves its own). A
# first build prints "built in"; the second pass, a cache hit, names the folder.
short_val_cache() {
  python -m trailtr_pl.prepare dataset=sim_organic_short | sed -n 's|^\[prepare\] sim_organic_short/val: using cache ||p'
}
short_val=$(short_val_cache)
if [[ -z "${short_val}" ]]; then short_val=$(short_val_cache); fi
if [[ -z "${short_val}" ]]; then
  echo "[window_19200] prepare dataset=sim_organic_short did not name its val cache folder" >&2
  exit 1
fi
report=(ckpt="${root}/stage${last_stage}/checkpoints/last.ckpt")
mean="${root}/mean_stage2_3.ckpt"
if [[ -n "${soup}" ]]; then
  mean="${root}/soup_stage4.ckpt"
  python -m trailtr_pl.average_checkpoints "${root}/stage4/checkpoints/last.ckpt" \
    "${root}/stage4_${soup}/checkpoints/last.ckpt" --out "${mean}"
  report=(ckpt="${mean}" reference_ckpt="${root}/stage3/checkpoints/last.ckpt")
elif (( last_stage == 3 )); then
  python -m trailtr_pl.average_checkpoints "${root}/stage2/checkpoints/last.ckpt" \
    "${root}/stage3/checkpoints/last.ckpt" --out "${mean}"
  report=(ckpt="${mean}" reference_ckpt="${root}/stage3/checkpoints/last.ckpt")
fi
python -m trailtr_pl.real_report "${report[@]}" "datasets=[av2,commonroad,${short_val}]"
echo "checkpoints in ${root}/stage1..${last_stage}/checkpoints"
if [[ -n "${soup}" ]]; then
  echo "fourth stages in ${root}/stage4 and ${root}/stage4_${soup}; their mean: ${mean}"
elif (( last_stage == 3 )); then
  echo "the mean of stages 2 and 3: ${mean}"
fi

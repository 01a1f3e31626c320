#!/usr/bin/env bash
# Reruns the paper-table sweeps with the quick recipe (profile=quick: 600 steps of 4 tiles), one job at a
# time on both cores, as the summaries in sweeps/results/ of 2026-12-18 were made:
#   sweeps/rerun_tables.sh > outputs/rerun_tables.log 2>&1   # about 5 hours on a quiet 2-core CPU
#
# One job on both cores runs 600 steps in about 9 minutes on the 2026-12-18 machine (`bench train`:
# 0.92 s/step alone; 0.54 on an earlier, faster machine). Two concurrent one-thread jobs were slower
# together than one job on two threads here, so the sweeps run one after another.
#
# The tables share one default configuration (sim_organic, ground-truth trails, sigma 1, 6 bins + speed,
# augmentation on, score head on). It is run once, with seeds 0, 1 and 2, in a sweep of its own
# (`default_seeds`); each table sweep then runs only its other rows, and the summaries merge the default
# rows and the tuned rule-based baseline in (`python -m trailtr_pl.summarize DIR --with DIR2 ...`; the
# README's "Paper tables" section lists the commands). Table 3 runs sigma = 2 and
# Table 4 runs 12 and 36 bins last (the paper's rows closest to the default: 44.6 / 43.4 / 43.2 AP).
# The second session (sigma 2, 12 and 36 bins, score head, Tables 2 and 1) is the tail of this script:
#   START_AT=7 sweeps/rerun_tables.sh > outputs/rerun_tables.log 2>&1   # skips the first 6 train jobs
# Table 5's fixed-tile job is capped at the augmented run's 600 steps (equal optimisation steps; its wall
# time is in the summary), where a plain epoch of fixed tiles is longer.
set -euo pipefail
cd "$(dirname "$0")/.."
# START_AT=N skips the first N-1 train jobs below (numbered in the log), to continue an interrupted rerun.
job=0
train() {
  job=$((job + 1))
  if (( job < ${START_AT:-1} )); then echo "=== skip job ${job}: train $*"; return; fi
  echo "=== $(date -u +%H:%M:%S) job ${job}: train $*"
  python -m trailtr_pl.train --multirun "$@"
}

# Every dataset cache first (reused when it is there). SKIP_DEFAULT_SEEDS=1 skips those and the default
# seeds (to continue a rerun whose default-seed sweep already ran).
if [[ -z "${SKIP_DEFAULT_SEEDS:-}" ]]; then
for preset in sim_organic sim_organic_original sim_grid_to_organic sim_grid_to_osm sim_combined; do
  python -m trailtr_pl.prepare "dataset=${preset}"
done
for sensor in camera_lidar radar; do
  python -m trailtr_pl.prepare dataset=sim_organic "sensor_source=${sensor}"
done

train experiment=table3_sigma sigma=1 seed=0,1,2 \
  hydra.sweep.dir='${paths.log_dir}/train/multirun/${now:%Y-%m-%d_%H-%M-%S}_default_seeds'
fi
# The tuned rule-based baseline (nothing to train: evaluated on the validation tiles of Tables 3-5).
[[ -n "${SKIP_RULE_BASED:-}" ]] || train experiment=table3_sigma model=rule_based sigma=1
train experiment=table3_sigma sigma=0,4,8
train experiment=table5_augmentation data.augment=false +trainer.max_steps=600
train experiment=table4_channels +channels=bins1_nospeed,bins1,bins4
# Not a paper table: the same default trained on generated + real-street towns (issue 15), for the
# real-data comparison against the default seeds.
train experiment=table3_sigma sigma=1 dataset=sim_mixed \
  hydra.sweep.dir='${paths.log_dir}/train/multirun/${now:%Y-%m-%d_%H-%M-%S}_sim_mixed'
train experiment=score_head model.net.score_head=false
[[ -n "${SKIP_RULE_BASED:-}" ]] || train experiment=table2_sensor_source model=rule_based
train experiment=table2_sensor_source sensor_source=camera_lidar,radar
[[ -n "${SKIP_RULE_BASED:-}" ]] || train experiment=table1_generalisation model=rule_based
train experiment=table1_generalisation dataset=sim_organic_original,sim_grid_to_organic,sim_grid_to_osm,sim_combined
# The rows closest to the default, dropped from the first session.
train experiment=table3_sigma sigma=2
train experiment=table4_channels +channels=bins12,bins36
echo "=== $(date -u +%H:%M:%S) all sweeps done"

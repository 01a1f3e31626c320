#!/usr/bin/env bash
# Reruns every paper-table sweep with the quick recipe (profile=quick: 600 steps of 4 tiles) on two
# concurrent streams of one thread each, as the summaries in sweeps/results/ were made:
#   sweeps/rerun_tables.sh            # about 2 hours on a quiet 2-core CPU; logs in outputs/rerun_*.log
#
# The tables share one default configuration (sim_organic, ground-truth trails, sigma 1, 6 bins + speed,
# augmentation on, score head on). It is run once, with seeds 0, 1 and 2, in a sweep of its own
# (`default_seeds`); each table sweep then runs only its other rows, and the summaries merge the default
# rows and the tuned rule-based baseline in (`python -m trailtr_pl.summarize DIR --with DIR2 ...`).
# Table 5's fixed-tile job is capped at the augmented run's 600 steps (equal optimisation steps; the
# summary's wall times show the step cost is the same), where a plain epoch of fixed tiles is longer.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_NUM_THREADS=1
common=(data.num_workers=1 data.persistent_workers=false)
train() { python -m trailtr_pl.train --multirun "$@" "${common[@]}"; }

# Every dataset cache first, one at a time, so that the streams never build the same one together.
for preset in sim_organic sim_organic_original sim_grid_to_organic sim_grid_to_osm sim_combined; do
  python -m trailtr_pl.prepare "dataset=${preset}"
done
for sensor in camera_lidar radar; do
  python -m trailtr_pl.prepare dataset=sim_organic "sensor_source=${sensor}"
done

stream_a() {
  train experiment=table3_sigma sigma=1 seed=0,1,2 hydra.sweep.dir='${paths.log_dir}/train/multirun/${now:%Y-%m-%d_%H-%M-%S}_default_seeds'
  train experiment=table4_channels +channels=bins1_nospeed,bins1,bins4,bins12,bins36
  train experiment=score_head model.net.score_head=false
}
stream_b() {
  train experiment=table3_sigma sigma=0,2,4,8
  train experiment=table1_generalisation dataset=sim_organic_original,sim_grid_to_organic,sim_grid_to_osm,sim_combined
  train experiment=table2_sensor_source sensor_source=camera_lidar,radar
  train experiment=table5_augmentation data.augment=false trainer.max_steps=600
  # The tuned rule-based baseline (nothing to train: it is evaluated on each table's validation tiles).
  train experiment=table1_generalisation model=rule_based
  train experiment=table2_sensor_source model=rule_based
}
stream_a > outputs/rerun_a.log 2>&1 &
stream_b > outputs/rerun_b.log 2>&1 &
echo "streams started: outputs/rerun_a.log, outputs/rerun_b.log"
wait
echo "all sweeps done; summaries: see the README's 'Paper tables' section for the summarize commands"

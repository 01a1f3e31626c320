# @package _global_
# The window recipe on training data built to cover the shared real samples' trail statistics (issue 15,
# "the simulated-vs-real statistics table shows the built-in training data covering the real samples'
# range"): the scene and fleet towns at real sensor rates (dataset sim_organic_plus_wide_scenes_rates)
# and quickstart_dr's per-trail lateral offset, wander and yaw noise, with the quickstart's keep
# fraction (the sparse log-uniform one cost CommonRoad 4.5 AP, README "Domain randomisation").
#   python -m trailtr_pl.train experiment=quickstart_coverage
#   python -m trailtr_pl.trail_stats experiment=quickstart_coverage tiles=training dataset@compare=av2 compare_split=val paths.data_root=../shared/data/real
# Measured (2026-12-24, docs/sim_to_real.md "Training data that covers the real samples"), share of the
# real values inside the training tiles' p1-p99: the sampling gap 0 -> 100 % on CommonRoad and 0 -> 74 %
# on AV2 (its other gaps are 0.0995 s), the lateral offsets on AV2 87 -> 93 % (road lanes) and 80 -> 95 %
# (connectors), heading noise 95 -> 98 %, yaw noise 89 -> 99 %. Trained in the seventeenth and eighteenth
# sittings (README "Where sim-to-real stands").
defaults:
  - quickstart_dr
  - quickstart_window
  - override /dataset: sim_organic_plus_wide_scenes_rates
  - _self_

data:
  keep_fraction: [0.3, 1.0]
  keep_fraction_scale: uniform
  trail_randomisation:
    # quickstart_dr's 0.3 m was measured on 0.5 s towns, where a segment is about 4 m long. At 10 Hz it is
    # 0.8 m, and the same jitter turns it five times as far: -19.8..+20.0 deg heading of motion minus lane
    # (p5-p95) and -29..+29 deg yaw minus motion on these tiles, against AV2's -10.5..+10.4 and
    # -9.3..+5.3. [0, 0.1] m measures -12.7..+12.7 and -11.2..+10.9 (AV2 98 % and 99 % inside, KS 0.12
    # and 0.14), and keeps 98.7 % of the moving points on a direction-matched lane (91.8 % with 0.3 m;
    # AV2 89 %, CommonRoad 99.7 %).
    position_jitter_m: [0.0, 0.1]
    # 0.7 m put 91 % of AV2's road-lane offsets inside; 0.9 m, the width the README suggested, 93 % (and
    # 95 % of the connector offsets). The rest lie beyond max_lateral_m (2 m), i.e. in the next lane.
    lateral_offset_std_m: 0.9

# sim_organic_plus_wide plus four towns recorded as roadside scenes (trailtr_pl.sim.scenes): every
# vehicle inside a 60 m disk, over 3 to 10 s, the way CommonRoad's NGSIM cameras, inD's drone and MONA's
# video record traffic, instead of 40 egos' views over 15 minutes. Why (issue 15): on the NGSIM
# arterial USA_Lanker-1_1 every learned checkpoint trails the tuned baseline by 20-38 AP; its trails
# are 4 s dashes on every lane at once (docs/sim_to_real.md "Where every checkpoint loses on
# CommonRoad"), which neither the fleet's towns nor 4 s windows of them (a few trails a tile) show.
# Track durations: CommonRoad median 5 s, p95 10 s (README trail-statistics table); 3-10 s spans it.
# The scene towns reuse network seeds of the fleet towns (two generated, two wide) with new traffic
# (sim_seed 1). Augmented training draws each tile's town uniformly, so 4 of 12 tiles are scenes.
# Measured (2026-12-24, docs/sim_to_real.md "Roadside scenes"): the scene towns' moving trails per lane-km
# 47 against CommonRoad's 36.7 (KS 0.12), track duration 4.5 s against 5 s. experiment=quickstart on this
# preset, four seeds against the quickstart towns of the same seeds: tile AP level (AV2 21.9 against
# 22.8, CommonRoad 21.0 against 20.9, organic_5 45.3 against 46.0), AV2 map F1 higher for every seed
# (+0.009 / +0.027 / +0.021 / +0.011) and above the tuned baseline's for three of four, CommonRoad map
# F1 level (0.705 both), USA_Lanker-1_1 not mended (43.5 against 41.8, baseline 73.9). On the long
# schedule (2026-12-24, `sweeps/window_19200.sh 1 sim_organic_plus_wide_scenes`, seed 1): level with the
# plain towns at 6,400 steps, and at 12,800 steps AV2 28.0 AP (map F1 0.594) and CommonRoad 31.7 (0.731)
# against 27.8 (0.582) and 29.5 (0.726), the first checkpoint above the tuned baseline on all four real
# figures; organic_5 51.9 against 53.7. At 19,200 steps (third stage) it fell back on the real samples
# (AV2 25.8, map F1 0.581; CommonRoad 29.8, 0.733; plain towns 28.5 / 32.9) as organic_5 rose to 54.2.
# Seed 0 at 12,800 steps: AV2 25.3 (0.597), CommonRoad 28.8 (0.722): both seeds' maps above the tuned
# baseline's on both samples (0.588 / 0.712), CommonRoad tile AP +10.9 and +8.0 over it.
# Seed 2 at 12,800 steps: AV2 25.3 (0.581), CommonRoad 26.1 (0.712, +5.3); the mean of its stages 2 and 3
# AV2 24.1 (0.589), CommonRoad 28.3 (0.730): over three seeds the tile-AP targets are not met.
# Not the default: the 19,200-step checkpoint is measured for one seed only, and every README figure
# of the quickstart, the learning curve and the paper tables was measured on sim_organic_plus_wide.
defaults:
  - sim_organic_plus_wide
  - _self_

name: sim_organic_plus_wide_scenes
scenes:
  count: 300              # scenes per town over its 15 minutes
  radius_m: 60.0          # the observed disk: a camera's or a drone's view of one junction or block
  min_seconds: 3.0
  max_seconds: 10.0
  anchor_min_speed_mps: 2.0  # scenes centred on moving vehicles: on any state 59 % of the rows stood in queues (CommonRoad 31 %)
splits:
  train:
    sources:
      scenes:
        _target_: trailtr_pl.sim.source.SimTownSource
        sensor: ${sensor_source}
        duration_s: ${dataset.organic.sim.duration_s}
        warmup_s: ${dataset.organic.sim.warmup_s}
        town_defaults: ${dataset.organic.sim.town_defaults}
        seed: 0
        scenes: ${dataset.scenes}
        towns:
          - {name: organic_scenes_1, network_seed: 1, sim_seed: 1, network: {kind: random, iterations: 60}}
          - {name: organic_scenes_3, network_seed: 3, sim_seed: 1, network: {kind: random, iterations: 60, min_distance_m: 100.0}}
          - {name: organic_wide_scenes_2, network_seed: 2, sim_seed: 1, network: {kind: random, iterations: 60, road_types: wide}}
          - {name: organic_wide_scenes_4, network_seed: 4, sim_seed: 1, network: {kind: random, iterations: 50, on_grid: true, road_types: wide}}

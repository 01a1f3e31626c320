# The training towns built to cover the shared real samples' trail statistics (issue 15): the twelve
# towns of sim_organic_plus_wide_scenes_rates (fleet and roadside-scene towns at 10, 5 and 2 Hz) plus two
# motorway towns from the real street layouts that ship with SUMO, recorded as roadside scenes.
# Why (trail_stats, experiment=quickstart_coverage against commonroad/val, 2026-12-24): the rows that
# sim_organic_plus_wide_scenes_rates leaves uncovered are CommonRoad's fastest rows and busiest tiles.
# Its moving rows reach 20.2 m/s at p95 (p95 of every row: MONA's merge 22.8, US-101 14.5 and 17.1),
# its tiles 449 moving trails per lane-km at p95: 92 % of its moving speeds and 88 % of its trails per lane-km lie
# inside the simulated p1-p99. The generated towns' freeways (25 m/s) are 80-200 m between junctions, so
# hardly anyone reaches their limit there; a motorway with slip roads and dense traffic is what was missing.
# Measured (2026-12-24, docs/sim_to_real.md "Motorway scene towns"; `python -m trailtr_pl.trail_stats
# experiment=quickstart_coverage dataset=sim_coverage tiles=training dataset@compare=commonroad
# compare_split=val paths.data_root=../shared/data/real`), share of CommonRoad's values inside the training
# tiles' p1-p99, against sim_organic_plus_wide_scenes_rates: moving trails per lane-km 88 -> 100 %, km
# driven per lane-km 91 -> 100 %, moving speed 92 -> 99 %, speed 91 -> 97 %; with clock_jitter_s below,
# AV2's sampling gap 74 -> 100 %; every other row of either sample within a point of before. Building the
# training split took 268-318 s beside a training run (bremen_highway_scenes 41 s, a10kw_scenes 57 s).
# Not trained yet.
#   python -m trailtr_pl.train experiment=quickstart_coverage dataset=sim_coverage
defaults:
  - sim_organic_plus_wide_scenes_rates
  - _self_

name: sim_coverage
# Argoverse 2's logs stamp each sweep when it was taken: their gaps alternate between 0.0995 and
# 0.1002 s, and 26 % of AV2's gaps lay below every simulated one (exact steps). Each sampling instant
# of a training recording is stamped up to 0.5 ms off (trailtr_pl.sim.clock), all its rows alike;
# validation and test keep exact steps.
clock_jitter_s: 0.0005
organic:
  splits:
    train:
      clock_jitter_s: ${dataset.clock_jitter_s}
wide:
  splits:
    train:
      clock_jitter_s: ${dataset.clock_jitter_s}
motorway:
  # Bremen's motorways are signed 120 and 160 km/h (33.3 and 44.4 m/s), beyond every real sample's
  # fastest rows (CommonRoad p99 23.5 m/s on MONA's merge); x0.6 gives 20 and 26.7 m/s. Measured on a
  # 300 s run of bremen_highway_scenes (2026-12-24): moving speeds 10.3 m/s median, 24.9 m/s p95, 28.7 p99
  # at a departure every 1.0 s; every 0.5 s jammed it (median 4.3 m/s), where US-101 flows at 9.7-9.9.
  # The A10 ring (a10kw) is signed 100 km/h and keeps its limits.
  demand: {period_s: 1.0, fringe_factor: 2.0, min_trip_m: 300.0}
splits:
  train:
    sources:
      scenes:
        clock_jitter_s: ${dataset.clock_jitter_s}
      motorway_scenes:
        _target_: trailtr_pl.sim.source.SimTownSource
        sensor: ${sensor_source}
        duration_s: ${dataset.organic.sim.duration_s}
        warmup_s: ${dataset.organic.sim.warmup_s}
        town_defaults: ${dataset.organic.sim.town_defaults}
        seed: 0
        scenes: ${dataset.scenes}
        clock_jitter_s: ${dataset.clock_jitter_s}
        towns:
          # 10 Hz as NGSIM's US-101 cameras, 5 Hz as MONA's merge video
          - {name: bremen_highway_scenes, sim_seed: 1, network: {kind: osm, name: bremen_highway, speed_factor: 0.6}, demand: "${dataset.motorway.demand}", simulation: {step_s: 0.1}}
          - {name: a10kw_scenes, sim_seed: 1, network: {kind: osm, name: a10kw}, demand: "${dataset.motorway.demand}", simulation: {step_s: 0.2}}

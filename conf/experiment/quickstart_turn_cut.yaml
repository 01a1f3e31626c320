# @package _global_
# quickstart_coverage on the fourteen towns of sim_coverage, with the turn cut of the trail randomisation
# (issue 15: the lateral-offset rows that stayed uncovered). Real drivers take the inside of left turns;
# SUMO's vehicles follow the internal lane's curve (docs/sim_to_real.md "Turn cut").
#   python -m trailtr_pl.train experiment=quickstart_turn_cut
#   python -m trailtr_pl.trail_stats experiment=quickstart_turn_cut tiles=training dataset@compare=av2 compare_split=val paths.data_root=../shared/data/real
# Measured (2026-12-25, twentieth sitting; outputs/trail_stats/s20/): lateral offset on connectors that turn
# across the opposing traffic (the trail_stats row of that name), median (p5 - p95): AV2 -1.16 m
# (-2.35 - +0.24), CommonRoad -0.48 m (-1.91 - +1.75), these training tiles without the cut -0.39 m
# (-1.73 - +1.20). Share of the real values inside the training tiles' p1-p99, AV2 / CommonRoad, without
# the cut -> with it: turns across traffic 91 -> 98 % / 93 -> 93 %, all junction connectors 94 -> 99 % /
# 97 -> 98 %, road lanes 93 -> 95 % / 100 -> 100 %; every other row of either sample within a point.
# With turn_cut_m [0, 1.5] and the 2 m clip: 94 % / 90 %, 97 % / 98 %, 94 % / 100 %.
defaults:
  - quickstart_coverage
  - override /dataset: sim_coverage
  - _self_

data:
  trail_randomisation:
    # Uniform per trail from none to 2 m: spans CommonRoad's turns (0.09 m left of the simulated median)
    # and AV2's (0.77 m left of it); the median cut, 1 m, puts the simulated median at -0.75 m, between them.
    turn_cut_m: [0.0, 2.0]
    # A 2 m clip would cap a cut on top of the -0.3 m mean offset and its 0.9 m spread; AV2's p5 on these
    # turns is -2.35 m. 2.5 m is also the report's own matching distance (stats.max_offset_m).
    max_lateral_m: 2.5

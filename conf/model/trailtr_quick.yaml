# TrailTR-small for short CPU schedules (profile=quick, experiment=quickstart).
defaults:
  - trailtr_small
  - _self_

net:
  dropout: 0.0                 # small data, short schedule: dropout only slows convergence (and costs 20% of CPU time)
  num_queries_one2many: 30     # at a third less compute; criterion.one2many_max_fill sizes k to fit
  out_levels: [2, 3, 4, 5]     # C2 (stride 4, 2 m cells at 0.5 m) too: the finest level places lines best
  num_sampling_points: 2       # per head and level: with four levels, fewer samples than 3 x 4, and cheaper
  dense_head: true             # see README "Model and training" for what each switch measured
  nms_distance_m: 1.0
  support_scale: 0.5           # score x mean(1 - exp(-support / 0.5)) along the line
  ridge_search_m: 2.0          # points snap to the trail-density ridge within +-2 m (chosen on the training towns)
  ridge_rescore: true          # and score x the fraction of points that found a ridge (training towns: +0.8 AP)

criterion:
  one2many_max_fill: 0.5       # k = min(6, 15 // N) copies of a tile's N lines
  quality_scale_m: 1.0         # matched score target exp(-chamfer / 1 m)

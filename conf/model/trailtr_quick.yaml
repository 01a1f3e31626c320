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
  spacing_penalty: 1.0         # after NMS, score x exp(-CV of the segment lengths) and a tile's scores over
  tile_score_power: 0.5        # the square root of its top score: chosen on 240 tiles of the training
                               # towns, two 1,000-step checkpoints: 41.7 / 43.1 -> 42.6 / 44.1 AP (README)

criterion:
  one2many_max_fill: 0.5       # k = min(6, 15 // N) copies of a tile's N lines
  quality_scale_m: 1.0         # matched score target exp(-chamfer / 1 m)

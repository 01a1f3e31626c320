# TrailTR (Hubbertz et al. 2025): ResNet-50 on the trail grid + MapTRv2 decoder, MapTRv2 figures.
# `net` is the nn.Module (trailtr_pl.model.trailtr.TrailTR), `criterion` its training loss; build each
# with hydra.utils.instantiate (the matcher is instantiated recursively inside the criterion).
net:
  _target_: trailtr_pl.model.trailtr.TrailTR
  grid: ${grid}                       # input channels and points per line m from the one GridSpec
  backbone: resnet50
  backbone_weights: null              # optional local ResNet state dict; nothing is downloaded
  out_levels: [3, 4, 5]               # C3..C5: strides 8, 16, 32 -> 13x25, 7x13, 4x7 on a 100x200 grid
  d_model: 256
  num_heads: 8
  num_layers: 6
  dim_feedforward: 512
  dropout: 0.1
  num_sampling_points: 4              # per head and level
  num_queries: 70                     # one-to-one, used at inference
  num_queries_one2many: 300           # training only
  score_head: true
  # Beyond the paper (off here, so `trailtr` is the paper's model; `trailtr_quick` turns them on):
  dense_head: false                   # auxiliary centerline + direction map on the stride-4 stage
  direction_bins: 8
  nms_distance_m: null                # Chamfer NMS at inference (metres); null keeps every line
  support_scale: null                 # rescore by direction-matched trail support at inference; null: off
  ridge_search_m: null                # snap points to the trail-density ridge within +- metres; null: off
  ridge_rescore: false                # with ridge snapping: score x fraction of the points that found a ridge
  ridge_nearest_ratio: null           # with ridge snapping: the nearest peak of at least this x the highest; null: the highest
  ridge_fill_gaps: false              # with ridge snapping: points without a ridge move with their line's snapped points
  spacing_penalty: null               # after NMS: score x exp(-penalty x unevenness of the point spacing); null: off
  tile_score_power: null              # after NMS: a tile's scores / (its top score)^power, 0 to 1; null: off

criterion:
  _target_: trailtr_pl.model.criterion.SetCriterion
  grid: ${grid}                       # the tile size measures edge directions in metres
  weight_cls: 2.0
  weight_pts: 5.0
  weight_dir: 0.005
  focal_alpha: 0.25
  focal_gamma: 2.0
  one2many_repeats: 6                 # k
  one2many_weight: 1.0                # lambda
  one2many_max_fill: null             # cap on the positive share of one-to-many queries; null: always k
  quality_scale_m: null               # null: binary score targets (paper); metres: varifocal quality targets
  varifocal_alpha: 0.75
  weight_dense: 1.0                   # used only with net.dense_head
  matcher:
    _target_: trailtr_pl.model.matcher.HungarianMatcher
    cost_class: 2.0
    cost_points: 5.0
    focal_alpha: 0.25
    focal_gamma: 2.0

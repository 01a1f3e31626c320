# Rule-based trail-map baseline (trail density mapping in the spirit of Colling et al. 2022): per
# direction bin threshold -> skeleton -> traced, oriented, linked polylines. Nothing is learned, so there
# is no criterion; `evaluate` runs it without a checkpoint. The values are tuned on the sim_organic
# training towns at the quickstart grid (python -m trailtr_pl.tune_rule_based experiment=quickstart; README,
# "Tuned rule-based baseline"), never on validation.
# Its own grid smoothing in cells: data.sigma follows it instead of the top-level `sigma` (the learned
# models' key); `model.grid_sigma=null` hands the smoothing back to `sigma`.
grid_sigma: 0.25
net:
  _target_: trailtr_pl.model.rule_based.RuleBasedExtractor
  grid: ${grid}                 # channel layout, tile geometry and points per line
  density_threshold: 0.5        # lane pixel: (neighbour-merged) density above this, in grid units (counts)
  min_length_m: 8.0             # shorter lines are dropped
  max_lines: 70                 # Q, as the learned model's queries
  merge_neighbour_bins: true    # threshold bins j-1 + j + j+1 (only with >= 4 bins)
  max_hole_px: 2                # holes of the lane mask up to this area are filled before thinning
  spur_length_m: 0.0            # dead-end skeleton branches up to this long are pruned
  smooth_window: 1              # moving average over traced pixels
  cover_radius_m: 2.5           # drop parts of a line this close to a longer one heading the same way
  link_gap_m: 12.0              # join a line's end to another's start this close...
  link_angle_deg: null          # ...when their headings differ by less (null: one bin width + 15 deg)
  score_scale: 2.0              # score = 1 - exp(-mean density / score_scale)

criterion: null

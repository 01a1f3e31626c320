# The quickstart's model: TrailTR-small of the quick profile on 10 decoder points per line, plus the
# half-turn ensemble, spacing and tile rescoring, and a narrower, nearest-peak ridge snap at inference.
# It is its own model config (not a key set by experiment=quickstart) so that `model=rule_based
# experiment=quickstart` replaces it whole.
defaults:
  - trailtr_quick
  - _self_

net:
  # The decoder works on 10 points per line, interpolated linearly to the grid's 20 for the loss, the
  # post-processing and the metric: the decoder is most of a step and its cost grows with the points,
  # so a step takes 0.51 s instead of 0.80 s (`bench train`), and 1,600 steps fit in 15 minutes where
  # 1,000 did before. Same machine, seed 0: 44.4 AP at 1,600 steps in 13 min 17 s wall, against 40.8 AP
  # for 20 points at 1,000 steps in 15 min 16 s (README "Quickstart").
  decoder_points: 10
  # At inference, also decode each tile turned by 180 degrees and fuse the two views' lines
  # (model/half_turn.py). 600-step default runs, 3 seeds: organic_5 +1.9 AP, CommonRoad +1.8, AV2 +0.2
  # (README "Model and training"). Off in the profile so the paper-table sweeps keep the setting they
  # were rerun with; `+inference.half_turn_ensemble=true` turns it on for any checkpoint.
  half_turn_ensemble: true
  # After NMS, score x exp(-CV of the segment lengths), then a tile's scores over the square root of its
  # top score: chosen on 240 tiles of the training towns, two 1,000-step checkpoints: 41.7 / 43.1 ->
  # 42.6 / 44.1 AP (README "Model and training"). Off in the profile, like the ensemble.
  spacing_penalty: 1.0
  tile_score_power: 0.5
  # Ridge snapping in a +-1.25 m window (the profile's +-2 m was chosen for an older, less exact model)
  # onto the nearest density peak of at least 0.3 x the window's highest, so that a line beside a busier
  # lane stays on its own. Chosen on 1,120 tiles of the training towns (`sim_organic_original` val):
  # 40.8 / 39.7 -> 42.2 / 41.4 AP for the seed-0 / seed-1 quickstart checkpoints (README "Model and
  # training"). Off in the profile, like the ensemble.
  ridge_search_m: 1.25
  ridge_nearest_ratio: 0.3
  # A point whose window finds no ridge (the line's end lies further off than the window reaches, or
  # runs past the trails) takes the shift interpolated from its line's snapped points instead of
  # staying put, so a line moves as a whole and its ends do not bend away. Chosen on the same 1,120
  # training-town tiles: the fresh-clone seed-0 / seed-1 checkpoints of 2026-12-21, 41.7 / 42.3 ->
  # 42.4 / 43.3 AP (README "Model and training"). Off in the profile, like the ensemble.
  ridge_fill_gaps: true

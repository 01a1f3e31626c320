# The quickstart's model: TrailTR-small of the quick profile, plus the half-turn ensemble at inference.
# It is its own model config (not a key set by experiment=quickstart) so that `model=rule_based
# experiment=quickstart` replaces it whole.
defaults:
  - trailtr_quick
  - _self_

net:
  # At inference, also decode each tile turned by 180 degrees and fuse the two views' lines
  # (model/half_turn.py). 600-step default runs, 3 seeds: organic_5 +1.9 AP, CommonRoad +1.8, AV2 +0.2
  # (README "Model and training"). Off in the profile so the paper-table sweeps keep the setting they
  # were rerun with; `+inference.half_turn_ensemble=true` turns it on for any checkpoint.
  half_turn_ensemble: true

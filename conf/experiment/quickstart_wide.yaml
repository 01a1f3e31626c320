# @package _global_
# The quickstart recipe trained on the four sim_organic towns plus four grown from the same network
# seeds with 4- and 5-lane roads (dataset sim_organic_plus_wide); validated and tested on the same
# held-out towns. The recipe for real recordings: the real samples' worst losses are on multi-lane
# roads, which the small towns lack. Seeds 0 / 1 / 2 (README "Real-data report"): organic_5 45.3 / 44.0
# / 44.3 AP (quickstart seeds 0 / 1: 47.1 / 45.5), CommonRoad 21.0 / 23.4 / 22.3 (quickstart 18.6 / 17.1,
# tuned baseline 20.8), AV2 20.8 / 19.7 / 21.7 (quickstart 21.5 / 19.6, baseline 14.9). The eight towns
# take twice as long to build.
#   python -m trailtr_pl.train experiment=quickstart_wide
defaults:
  - quickstart
  - override /dataset: sim_organic_plus_wide

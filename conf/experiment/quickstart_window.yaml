# @package _global_
# The quickstart with short recordings cut from the simulated ones (issue 15, item 2): half of the
# training tiles keep only the traffic of one time window of 8 to 60 s.
#   python -m trailtr_pl.train experiment=quickstart_window
# Why: on the shared real samples a third of the GT lines lie less than 80 % inside the trail mask (the
# cells some trail covers): 43 of 131 on CommonRoad, 22 of 68 on AV2, against 89 of 1,082 (8 %) on the
# validation town organic_5. The recordings are short (track duration p95 10 s on CommonRoad, 15.5 s on
# AV2; README "Simulated training data against the real samples"), so trails cover a lane over part of
# its length, while 15 simulated minutes cover every lane end to end. The quickstart model finds 17-23 %
# of those partly covered CommonRoad lines within 1.5 m, against 84-96 % of the well covered ones.
# The window's range spans the real scenes (10-16 s) up to a minute of traffic; the other half of the
# tiles keep the whole recording, as an hours-long dataset (nuPlan) would give.
# Measured (2026-12-21, 1,600 steps, real_report; docs/sim_to_real.md "Where the learned lines go wrong"): no gain.
# Seeds 0 / 1: organic_5 43.3 / 41.6 AP (quickstart 46.1 / 46.5), AV2 20.5 / 19.0 (22.9 / 21.1),
# CommonRoad 21.3 / 20.2 (22.0 / 21.8). It finds more of the partly covered CommonRoad lines (50-80 %
# inside the mask: 42-45 % within 1.5 m, against 26 %) but fewer of the covered ones. With
# data.recording_window.probability=0.2 (seed 0): 44.8 / 22.5 / 21.4. At 3,200 steps
# (trainer.max_epochs=16 trainer.check_val_every_n_epoch=8, seed 0): 48.0 / 25.5 / 24.7, against
# quickstart_long's 50.9 / 23.5 / 23.2; seed 1: 47.3 / 25.0 / 24.5. The best real-data AP so far.
defaults:
  - quickstart

data:
  recording_window:
    probability: 0.5
    seconds: [8.0, 60.0]

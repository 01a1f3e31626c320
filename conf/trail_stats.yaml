# `python -m trailtr_pl.trail_stats dataset=NAME [split=train|val|test] [dataset@compare=NAME compare_split=val]`
# Trail statistics of one split of a dataset preset (or `dataset=folder dataset.path=DIR`), measured on the
# tiles, trails and lanes that training and evaluation use (the `data` settings: tile size, support
# filter). With `dataset@compare=NAME` a second preset (`compare.path=DIR` for `folder`) is measured the
# same way and compared statistic by statistic. Writes trail_stats.json, trail_stats.md and PNGs into
# <run folder>/trail_stats/. The real presets read ${paths.data_root}, e.g.
#   python -m trailtr_pl.trail_stats dataset=sim_organic dataset@compare=av2 paths.data_root=../shared/data/real
defaults:
  - train
  - dataset@compare: null
  - _self_

task_name: trail_stats
split: train
compare_split: val           # the split of the compared dataset (the real presets define train and val)
rebuild: false               # as in prepare: build the source splits again
# Where the first dataset's tile statistics (trail amount per lane-km, lane length and GT lines per tile,
# GT inside the trail mask) and moving-point statistics (lateral offset, heading and yaw noise) come
# from: `grid`, the fixed evaluation tiles and the points of its recordings, or `training`, the first
# `training_tiles` augmented tiles as training draws them with the `data` settings (random centre and
# rotation, keep fraction, recording window, trail randomisation) and the moving segments they draw
# (the point statistics only with data.trail_randomisation on: otherwise those are recorded points), e.g.
#   python -m trailtr_pl.trail_stats experiment=quickstart_window tiles=training dataset@compare=av2 ...
# The per-trail and per-row statistics (track length, gaps, speed) are always the recordings'.
tiles: grid
training_tiles: 2000

stats:
  min_speed_mps: 2.0         # moving points (speed of motion from the positions), for lane match and headings
  stationary_speed_mps: 1.0  # rows slower than this count as stationary
  max_offset_m: 2.5          # a moving point farther than this from every direction-matched lane is off-lane
  yaw_tolerance_deg: 30.0    # lane direction vs direction of motion, for the match
  min_tile_lane_m: 30.0      # trails/points per lane-km only over tiles with at least this much map lane
  max_points: 200000         # moving points matched to the lanes per dataset folder (evenly spread; null: all)
  max_tiles: null            # tiles per dataset folder for the tile statistics (evenly spread; null: all)
hydra:
  help:
    app_name: python -m trailtr_pl.trail_stats
    header: |
      == python -m trailtr_pl.trail_stats ==
      Trail statistics of a dataset split (trails and points per lane-km, tiles with GT, GT lines per tile,
      signed lateral offset by lane kind, speed, track length, sampling gaps, heading noise), and with
      dataset@compare=NAME [compare_split=val] a side-by-side comparison sorted by where they differ most.

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.

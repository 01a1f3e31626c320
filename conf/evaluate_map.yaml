# `python -m trailtr_pl.evaluate_map pred=MAP_DIR/lanes.geojson gt=DATASET_DIR [out=metrics.json]`
defaults:
  - hydra: default
  - paths: default
  - _self_

task_name: evaluate_map
pred: ???                  # a lanes.geojson (or a map folder holding one)
gt: ???                    # a trail dataset folder with lanes.geojson (or the lanes.geojson itself)
out: null                  # json path; null: metrics.json in the run folder
tol_m: 1.0
max_angle_deg: 45.0
end_window_m: 3.0
slack_m: 5.0
# Predicted length farther than this from every GT lane lies where the GT map has none (a cropped
# map, a parking lot); reported apart, with the precision without it (precision_mapped).
unmapped_m: 5.0
# Recall against the GT lanes that the GT dataset's own trails support (yaw-matched, as for tile GT);
# false: against every lane of the map, driven or not. Precision always counts every GT lane.
supported_only: true
min_support_fraction: 0.5
hydra:
  help:
    app_name: python -m trailtr_pl.evaluate_map
    header: |
      == python -m trailtr_pl.evaluate_map ==
      Whole-map geometric and topological precision/recall/F1 of a predicted map (pred=DIR or
      lanes.geojson) against a trail dataset's lanes (gt=DIR).

      Override any key as key=value; keys not in the config need a + prefix (+trainer.max_steps=5).
      Quote values with spaces or non-ASCII characters for Hydra and the shell: 'dataset.path="/my data"'.

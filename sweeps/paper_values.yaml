# Every figure of the TrailTR paper's five tables: Hubbertz et al., "Inferring Driving Maps by Deep
# Learning-based Trail Map Extraction", CVPR Workshop on Autonomous Driving (WAD) 2025, taken from its
# LaTeX source (`source`, relative to the project root). A test checks that each `line` of the .tex
# holds its figure and that no figure of a table is left out (tests/test_paper_values.py).
#
# Layout: `tables` lists the paper's tables in order. A table has its number, LaTeX label, caption
# (and the line it is on), the metric, its label columns, and `sweep`: the sweep here that is its
# analogue (conf/experiment/<sweep>.yaml). A row has its labels (one per column, as printed; "" where the
# paper leaves the cell blank), its figure `AP`, the .tex `line` it comes from, and `analogues`: the
# jobs here that play its part, each `match` being settings a job must have (its command-line override,
# else its Hydra group choice, else its config value under that dotted key), in `sweep` (default: the
# table's). `real_data: true` marks an analogue that needs a real dataset (a conf/<key>/<value>.yaml
# that the sweep only runs when it is given, e.g. `dataset=nuscenes_geo,nuplan,nuscenes_nuplan`).
# A row without analogues (MapTRv2, a camera-based online mapper, is not implemented here) has `[]`.
# `note` says where an analogue is loose. Paper figures never apply to jobs matching `not_for`.
source: ../shared/docs/paper/trailtr-cvprw2025.tex
metric: AP in percent, the mean of the AP at Chamfer thresholds 0.5, 1.0 and 1.5 m, on the validation split
not_for:
  model: [rule_based]   # the paper has no rule-based rows
tables:
  - table: 1
    label: tab:gen_areas_results
    caption: Validation split performance of MapTRv2 in comparison to our approach (TrailTR) for different training and validation splits.
    caption_line: 184
    metric: Validation Split AP
    columns: [Model, Training Data, Validation Data]
    sweep: table1_generalisation
    rows:
      - labels: {Model: MapTRv2, Training Data: "nuScenes, original train split", Validation Data: "nuScenes, original val split"}
        AP: 53.3
        line: 191
        analogues: []
      - labels: {Model: TrailTR, Training Data: "nuScenes, original train split", Validation Data: "nuScenes, original val split"}
        AP: 56.4
        line: 192
        analogues:
          - match: {dataset: sim_organic_original}
          - match: {dataset: nuscenes}
            real_data: true
      - labels: {Model: MapTRv2, Training Data: "nuScenes, geographical train split", Validation Data: "nuScenes, geographical val split"}
        AP: 30.5
        line: 196
        analogues: []
      - labels: {Model: "", Training Data: "", Validation Data: "+ trail area masking"}
        AP: 27.2
        line: 197
        analogues: []
        note: MapTRv2 (the row above) scored only where there are trails
      - labels: {Model: TrailTR, Training Data: "nuScenes, geographical train split", Validation Data: "nuScenes, geographical val split"}
        AP: 44.6
        line: 198
        analogues:
          - match: {dataset: sim_organic}
          - match: {dataset: nuscenes_geo}
            real_data: true
          # The paper's model has no classification head: the score-head sweep's job without one, on
          # the default data, is this row's analogue too.
          - sweep: score_head
            match: {model.net.score_head: false}
      - labels: {Model: TrailTR, Training Data: "nuPlan, original train split", Validation Data: "nuPlan, original val split"}
        AP: 70.3
        line: 202
        analogues:
          - match: {dataset: nuplan}
            real_data: true
        note: no simulated analogue (no sim preset has nuPlan's trail density with an original split)
      - labels: {Model: TrailTR, Training Data: "nuScenes, geographical train split", Validation Data: "nuPlan, original val split"}
        AP: 34.0
        line: 206
        analogues:
          - match: {dataset: sim_grid_to_organic}
        note: cross-dataset transfer; here train on grid towns, validate on organic towns (no real-data preset)
      - labels: {Model: TrailTR, Training Data: "nuPlan, original train split", Validation Data: "nuScenes, geographical val split"}
        AP: 35.0
        line: 207
        analogues:
          - match: {dataset: sim_grid_to_osm}
        note: loose; cross-dataset transfer the other way; here train on grid towns, validate on OpenStreetMap networks
      - labels: {Model: TrailTR, Training Data: "nuScenes, geographical train split + nuPlan, original train split", Validation Data: "nuPlan, original val split"}
        AP: 69.7
        line: 208
        analogues: []
        note: no analogue (sim_combined and nuscenes_nuplan validate on the organic / nuScenes side)
      - labels: {Model: TrailTR, Training Data: "nuScenes, geographical train split + nuPlan, original train split", Validation Data: "nuScenes, geographical val split"}
        AP: 44.3
        line: 209
        analogues:
          - match: {dataset: sim_combined}
          - match: {dataset: nuscenes_nuplan}
            real_data: true

  - table: 2
    label: tab:gen_input_mod_results
    caption: Validation split performance of MapTRv2 in comparison to our approach (TrailTR) on geographical nuScenes training and validation splits with different input data foundation modalities.
    caption_line: 216
    metric: Validation Split AP
    columns: [Model, Input Data Foundation, Training Data, Validation Data]
    sweep: table2_sensor_source
    rows:
      - labels: {Model: MapTRv2, Input Data Foundation: Camera, Training Data: "nuScenes, geo. train split", Validation Data: "nuScenes, geo. val split"}
        AP: 30.5
        line: 223
        analogues: []
      - labels: {Model: TrailTR, Input Data Foundation: Ground truth, Training Data: "nuScenes, geo. train split", Validation Data: "nuScenes, geo. val split"}
        AP: 44.6
        line: 224
        analogues:
          - match: {sensor_source: ground_truth}
      - labels: {Model: TrailTR, Input Data Foundation: Camera + Lidar, Training Data: "nuScenes, geo. train split", Validation Data: "nuScenes, geo. val split"}
        AP: 43.7
        line: 225
        analogues:
          - match: {sensor_source: camera_lidar}
        note: the paper tracks with FocalFormer3D; here simulated tracking errors (conf/sensor_source/camera_lidar.yaml)
      - labels: {Model: TrailTR, Input Data Foundation: Radar, Training Data: "nuScenes, geo. train split + nuPlan, original train split", Validation Data: closed Las Vegas dataset}
        AP: 30.0
        line: 229
        analogues:
          - match: {sensor_source: radar}
        note: loose; the paper trains on exact tracks of nuScenes + nuPlan and validates on a closed radar dataset; here train and validate on simulated radar tracks

  - table: 3
    label: tab:ablation_studies_smoothing
    caption: Different smoothing settings and the corresponding performance on the geographical nuScenes validation split.
    caption_line: 296
    metric: Validation Split AP
    columns: [Smoothing Settings]
    sweep: table3_sigma
    rows:
      - labels: {Smoothing Settings: No smoothing}
        AP: 44.1
        line: 303
        analogues:
          - match: {sigma: 0}
      - labels: {Smoothing Settings: "Gaussian smoothing, sigma = 1"}
        AP: 44.1
        line: 304
        analogues:
          - match: {sigma: 1}
      - labels: {Smoothing Settings: "Gaussian smoothing, sigma = 2"}
        AP: 44.6
        line: 305
        analogues:
          - match: {sigma: 2}
      - labels: {Smoothing Settings: "Gaussian smoothing, sigma = 4"}
        AP: 41.5
        line: 306
        analogues:
          - match: {sigma: 4}
      - labels: {Smoothing Settings: "Gaussian smoothing, sigma = 8"}
        AP: 38.9
        line: 307
        analogues:
          - match: {sigma: 8}

  - table: 4
    label: tab:ablation_studies_channel_variation
    caption: Different channel combinations and binning strategies with the corresponding performance on the geographical nuScenes validation split.
    caption_line: 314
    metric: Validation Split AP
    columns: [Channel Settings]
    sweep: table4_channels
    rows:
      - labels: {Channel Settings: Single trail grid channel}
        AP: 9.4
        line: 321
        analogues:
          - match: {channels: bins1_nospeed}
      - labels: {Channel Settings: "+ speed profile"}
        AP: 36.9
        line: 322
        analogues:
          - match: {channels: bins1}
      - labels: {Channel Settings: "n = 4 channel bins + speed profile"}
        AP: 44.1
        line: 323
        analogues:
          - match: {channels: bins4}
      - labels: {Channel Settings: "n = 6 channel bins + speed profile"}
        AP: 44.6
        line: 324
        analogues:
          - match: {channels: bins6}
      - labels: {Channel Settings: "n = 12 channel bins + speed profile"}
        AP: 43.4
        line: 325
        analogues:
          - match: {channels: bins12}
      - labels: {Channel Settings: "n = 36 channel bins + speed profile"}
        AP: 43.2
        line: 326
        analogues:
          - match: {channels: bins36}

  - table: 5
    label: tab:ablation_studies_augmentation
    caption: Training with and without augmented samples from the nuScenes geographical training split and the corresponding performance on the geographical nuScenes validation split.
    caption_line: 344
    metric: Validation Split AP
    columns: [Training Samples]
    sweep: table5_augmentation
    rows:
      - labels: {Training Samples: Training without augmented samples}
        AP: 25.2
        line: 351
        analogues:
          - match: {data.augment: false}
      - labels: {Training Samples: Training with augmented samples}
        AP: 44.6
        line: 352
        analogues:
          - match: {data.augment: true}

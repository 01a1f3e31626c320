# Generated and real-street towns together (issue 15, item 3): training = the four generated organic
# training towns of sim_organic plus every real-street town (OpenStreetMap networks shipped with SUMO,
# trailtr_pl.sim.osm), validation and test = sim_organic's held-out organic_5 and organic_6 exactly, so
# a model trained here compares with the quickstart on the same held-out towns. No real-street town is
# in val/test, so the splits stay geographically disjoint.
#
# Balance: augmented training draws each tile's town uniformly (TrailDataModule with train_weights
# null), so 4 generated and 6 real-street towns give them 40 % and 60 % of the tiles. `data.train_weights`
# cannot rebalance this from a preset: it takes one weight per `data.train_dirs` entry, and with a dataset
# preset those are empty (the folders come from the dataset cache), so any list is rejected.
# Real-street towns use the crops of sim_osm (Berlin halves, northern Braunschweig) and the whole of the
# other networks. Left out: braunschweig_fokr (3.4 lane-km, under the 5 lane-km of a town; a detailed map
# of a junction inside the braunschweig network's area whose northern half overlaps braunschweig_north).
# ingolstadt (2.5 lane-km) stays in: it is an existing sim_osm town and another city.
defaults:
  - sim_organic@organic
  - _self_

name: sim_mixed
splits:
  train:
    _target_: trailtr_pl.sources.combined.CombinedSource
    sources:
      generated: ${dataset.organic.splits.train}
      real:
        _target_: trailtr_pl.sim.source.SimTownSource
        sensor: ${sensor_source}
        num_egos: ${dataset.organic.sim.num_egos}
        sensor_range_m: ${dataset.organic.sim.sensor_range_m}
        duration_s: ${dataset.organic.sim.duration_s}
        warmup_s: ${dataset.organic.sim.warmup_s}
        town_defaults: ${dataset.organic.sim.town_defaults}
        seed: 0
        towns:
          - {name: berlin_west, network: {kind: osm, name: berlin, crop: [470, 40, 1300, 1710]}}
          - {name: berlin_east, network: {kind: osm, name: berlin, crop: [1600, 40, 2420, 1710]}}
          - {name: braunschweig_north, network: {kind: osm, name: braunschweig, crop: [0, 620, 1600, 1090]}}
          - {name: ingolstadt, network: {kind: osm, name: ingolstadt}}
          - {name: a10kw, network: {kind: osm, name: a10kw}}
          - {name: bremen_highway, network: {kind: osm, name: bremen_highway}}
  val: ${dataset.organic.splits.val}
  test: ${dataset.organic.splits.test}

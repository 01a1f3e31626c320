# Real road networks shipped with SUMO (OpenStreetMap), cropped to towns of 1-2 km². Geographically
# disjoint split: train on two halves of Berlin-Adlershof and northern Braunschweig, validate on Ingolstadt
# (another city), test on the A10 motorway interchange. Crops are [xmin, ymin, xmax, ymax] in each
# network's own frame; netconvert keeps edges that reach into a crop, so the two Berlin crops leave a
# 300 m gap (their lanes end up 100 m apart). Variant: sim_osm_original.
defaults:
  - sim_organic
  - _self_

name: sim_osm
splits:
  train:
    towns:
      - {name: berlin_west, network: {kind: osm, name: berlin, crop: [470, 40, 1300, 1710]}}
      - {name: berlin_east, network: {kind: osm, name: berlin, crop: [1600, 40, 2420, 1710]}}
      - {name: braunschweig_north, network: {kind: osm, name: braunschweig, crop: [0, 620, 1600, 1090]}}
  val:
    towns:
      - {name: ingolstadt, network: {kind: osm, name: ingolstadt}}
  test:
    towns:
      - {name: a10kw, network: {kind: osm, name: a10kw}}

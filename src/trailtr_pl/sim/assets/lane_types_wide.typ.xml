<?xml version="1.0" encoding="UTF-8"?>
<!-- Extra road types for generated towns with wide roads (road_types: wide), read after
     lane_types.typ.xml: four-lane boulevards and five-lane freeway-like roads, the multi-lane arterials
     and highways of CommonRoad's NGSIM recordings (Lankershim, Peachtree, US-101) that the town types
     (at most three lanes) never show. -->
<types>
  <type id="boulevard" priority="6" numLanes="4" speed="16.67" width="3.60" disallow="pedestrian bicycle"/>
  <type id="freeway" priority="7" numLanes="5" speed="25.00" width="3.70" disallow="pedestrian bicycle"/>
</types>

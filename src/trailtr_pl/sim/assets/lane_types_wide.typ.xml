<?xml version="1.0" encoding="UTF-8"?>
<!-- Road types for generated towns with wide roads (road_types: wide): the town types of
     lane_types.typ.xml plus four-lane boulevards and five-lane freeway-like roads, the multi-lane
     arterials and highways of CommonRoad's NGSIM recordings (Lankershim, Peachtree, US-101) that the
     town types (at most three lanes) never show. -->
<types>
  <type id="residential_narrow" priority="1" numLanes="1" speed="8.33" width="2.80" disallow="pedestrian bicycle"/>
  <type id="residential" priority="2" numLanes="1" speed="13.89" width="3.20" disallow="pedestrian bicycle"/>
  <type id="collector" priority="3" numLanes="2" speed="13.89" width="3.00" disallow="pedestrian bicycle"/>
  <type id="arterial" priority="4" numLanes="2" speed="16.67" width="3.50" disallow="pedestrian bicycle"/>
  <type id="avenue" priority="5" numLanes="3" speed="16.67" width="3.75" disallow="pedestrian bicycle"/>
  <type id="boulevard" priority="6" numLanes="4" speed="16.67" width="3.60" disallow="pedestrian bicycle"/>
  <type id="freeway" priority="7" numLanes="5" speed="25.00" width="3.70" disallow="pedestrian bicycle"/>
</types>

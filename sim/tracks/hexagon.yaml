# A lanes track: any closed polygon of straight lanes, corners listed in travel order (here
# counter-clockwise). Each corner square's edges are square to its own lanes. A regular hexagon
# turns 60 deg a corner: run square_track with --set turn_angle=60deg.
kind: lanes
lane_width: 25 cm
margin: 0.4 m
corners:
  - [-0.45 m, -0.779 m]
  - [0.45 m, -0.779 m]
  - [0.9 m, 0 m]
  - [0.45 m, 0.779 m]
  - [-0.45 m, 0.779 m]
  - [-0.9 m, 0 m]
colours: {blue: 862, red: 730, floor: 1023}

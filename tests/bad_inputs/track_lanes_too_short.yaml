kind: lanes
lane_width: 25 cm
corners: [[0 m, 0 m], [0.2 m, 0 m], [0.1 m, 1 m]]

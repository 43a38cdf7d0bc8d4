kind: lanes
corners: [[0 m, 0 m], [1 m, 0 m], [2 m, 0 m], [3 m, 0 m]]

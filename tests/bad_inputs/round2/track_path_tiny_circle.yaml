# one circle of 2 mm across: it ran for ever
kind: path
from: [0 m, 0 m, 0 deg]
segments: [{arc: 1 mm, angle: 360 deg}]

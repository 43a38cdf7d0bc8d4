kind: path
from: [0 m, 0 m, 0 deg]
segments:
  - {straight: 1 m}
  - {arc: 0.3 m, angle: 180 deg}

# A line with two hairpins: a 5 cm-radius 180 deg turn to the left and a 6 cm one to the right,
# closed by two wide arcs (15 and 26 cm). Issue 30: where a line follower's axle must cut inside
# the line although its sensors stay on it, and where a simulator's tight curves are tested
# against Enki's (docs/fidelity.md).
#   thymio-fsm run machines/line_follower.yaml --track hairpin --laps 3 --plot hairpin.png
kind: path
width: 3 cm
from: [-0.3 m, -0.26 m, 0 deg]
segments:
  - {straight: 0.6 m}
  - {arc: 5 cm, angle: 180 deg}
  - {straight: 0.3 m}
  - {arc: 6 cm, angle: -180 deg}
  - {straight: 0.3 m}
  - {arc: 15 cm, angle: 180 deg}
  - {straight: 0.6 m}
  - {arc: 26 cm, angle: 180 deg}

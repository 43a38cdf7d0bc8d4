# A 2 x 2 m arena of white paper with eight boxes: where machines/explorer.yaml roams (issue 29's
# arena). Run it for a time, with walls at the border: no lanes, no laps.
#   thymio-fsm run machines/explorer.yaml --track boxes --walls --max-time 600
kind: arena
width: 2 m
height: 2 m
start: [0 m, 0 m, 0 deg]
obstacles:
  - {box: [0.55 m, 0.5 m], size: [20 cm, 12 cm], angle: 20 deg}
  - {box: [-0.5 m, 0.6 m], size: [15 cm, 15 cm]}
  - {box: [-0.6 m, -0.45 m], size: [25 cm, 8 cm], angle: -35 deg}
  - {box: [0.45 m, -0.6 m], size: [12 cm, 12 cm], angle: 45 deg}
  - {box: [0.0 m, 0.55 m], size: [10 cm, 30 cm]}
  - {box: [0.0 m, -0.55 m], size: [30 cm, 10 cm], angle: 10 deg}
  - {box: [0.7 m, 0.0 m], size: [8 cm, 20 cm]}
  - {box: [-0.7 m, 0.05 m], size: [14 cm, 10 cm], angle: 60 deg}

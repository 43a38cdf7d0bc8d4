# A line-following track: a 3 cm black line on white paper, two 1 m straights joined by
# half-circles of 30 cm radius, travelled counter-clockwise. Readings as Enki's Thymio II gives
# them over black (76) and white (938).
kind: path
width: 3 cm                 # the line; a lap is good while the sensors' midpoint (a path's judged point) stays within 3 cm of its middle
from: [-0.5 m, -0.3 m, 0 deg]
segments:
  - {straight: 1 m}
  - {arc: 0.3 m, angle: 180 deg}
  - {straight: 1 m}
  - {arc: 0.3 m, angle: 180 deg}
colours: {black: 76, white: 938}
roles: {line: black, floor: white}

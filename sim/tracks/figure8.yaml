# A line-following track that crosses itself: two 25 cm circles, centres 80 cm apart, joined by
# straights that cross at the middle at 77 deg. The robot goes clockwise round the right loop and
# counter-clockwise round the left one; at the crossing it must go straight over the other line.
# The arcs turn 180 deg + 2 x 38.68 deg, where sin(38.68 deg) = 0.25 / 0.40.
kind: path
width: 3 cm
from: [0 m, 0 m, 38.682 deg]
segments:
  - {straight: 0.31225 m}
  - {arc: 0.25 m, angle: -257.364 deg}
  - {straight: 0.62450 m}
  - {arc: 0.25 m, angle: 257.364 deg}
  - {straight: 0.31225 m}
colours: {black: 76, white: 938}
roles: {line: black, floor: white}

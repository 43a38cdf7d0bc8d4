# A bigger square: 1.5 m between corner centres, the report's 25 cm lanes.
kind: square
side: 1.5 m
lane_width: 25 cm
margin: 0.4 m
colours: {blue: 862, red: 730, floor: 1023}

# The report's 1 m square with narrower, 20 cm lanes: run square_track with --set lane_width=0.2m.
kind: square
side: 1.0 m
lane_width: 20 cm
margin: 0.5 m
colours: {blue: 862, red: 730, floor: 1023}

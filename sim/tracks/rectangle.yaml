# A long circuit: 2.5 x 1.2 m between corner centres, 25 cm lanes, red corner squares.
# Its 2.25 m lanes ask for a finer exit alignment than the square's 0.75 m ones: a 1 deg heading
# error drifts 3.4 cm by the end of a judged stretch, most of the 4.2 cm tolerance.
kind: rectangle
width: 2.5 m
height: 1.2 m
lane_width: 25 cm
margin: 0.3 m
colours: {blue: 862, red: 730, floor: 1023}

# The report's square as Enki's Thymio II reads it (Enki's ground response to blue (110,111,255),
# red (255,70,71) and white paper): lane 800, corner 650, floor 938. square_track needs only its
# colours overridden here: --set blue=800 --set red=650 --set floor=938.
kind: square
side: 1.0 m
lane_width: 25 cm
margin: 0.5 m
colours: {blue: 800, red: 650, floor: 938}

# A user's own circuit, for the README's "Your own track and floor": a 1.2 m square of 20 cm lanes,
# painted on a floor that Enki's Thymio reads (lane 800, corners 650, floor 938).
kind: square
side: 1.2 m
lane_width: 20 cm
margin: 0.4 m
colours: {blue: 800, red: 650, floor: 938}

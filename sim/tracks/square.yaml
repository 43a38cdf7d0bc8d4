# The report's circuit ("Robotics: Final Project", Figure 1): four blue lanes on a square with red
# corner squares, on a CoppeliaSim floor that reads 1023. The report gives no dimensions:
# 25 cm lanes put the end of the 0.2 m advance (§III) at the middle of a corner square,
# counting the 7.2 cm by which the sensors lead the axle (12.5 + 7.2 = 19.7 cm: the report's 0.2 m).
kind: square
name: square
side: 1.0 m            # corner centre to corner centre
lane_width: 0.25 m
margin: 0.5 m          # floor around the square, room to get lost
resolution: 1 mm
colours: {blue: 862, red: 730, floor: 1023}        # report §II
roles: {lane: blue, corner: red, floor: floor}

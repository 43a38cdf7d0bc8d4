# The report's circuit (../shared/seed, Figure 1): four blue lanes on a square with red
# corner squares, on a CoppeliaSim floor that reads 1023. The report gives no dimensions:
# 25 cm lanes put the end of the 0.2 m advance (§III) near the middle of a corner square,
# counting the 7.2 cm by which the sensors lead the axle (7.2 + 20 - 12.5 = 14.7 cm past the
# red edge for the sensors, 12.8 cm for the axle: the corner's centre is at 12.5 cm).
kind: square
name: square
side: 1.0 m            # corner centre to corner centre
lane_width: 0.25 m
margin: 0.5 m          # floor around the square, room to get lost
resolution: 1 mm
colours: {lane: 862, corner: 730, floor: 1023}   # report §II

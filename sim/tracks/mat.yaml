# An image track, as a user would make one: a PNG of a painted mat (here a 1.6 x 1.0 m circuit of
# 25 cm lanes, drawn at 2 mm a pixel), each pixel colour named under 'pixels:', the colours' readings
# under 'colours:', and the lanes' corner centres (in metres, the image centred on the origin) so
# that laps can be counted.
kind: image
image: mat.png
resolution: 2 mm
colours: {blue: 862, red: 730, floor: 1023}
pixels: {'#3c5aeb': blue, '#e13232': red, '#fafaf6': floor}
roles: {floor: floor}
corners:
  - [-0.8 m, -0.5 m]
  - [0.8 m, -0.5 m]
  - [0.8 m, 0.5 m]
  - [-0.8 m, 0.5 m]
lane_width: 25 cm

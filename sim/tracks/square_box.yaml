# The report's square, 1.5 m between corner centres, with a box on the middle of its second lane:
# the report's own "obstacles on the road" (§VII, possible improvements), for machines/square_obstacles.yaml.
# A lap is not judged where the box stands on the lane, from where a robot on the middle has it in
# sight to as far past it (docs/tracks.md, "Obstacles"); the rest of that lane is.
#   thymio-fsm run machines/square_obstacles.yaml --track square_box
kind: square
side: 1.5 m
lane_width: 25 cm
margin: 0.4 m
colours: {blue: 862, red: 730, floor: 1023}
obstacles:
  - {box: [0.75 m, 0 m], size: [12 cm, 12 cm]}

# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# A second Thymio on the report's square, behind the first (§VII: "or, why not, other Thymios"):
# square_obstacles that never goes round. Whenever its front proximity sensors see the robot ahead,
# on a lane or going into a corner, it stops, and it goes on once nothing has been in sight for 1 s,
# so it keeps its distance: the robot ahead is never within 14 cm of its sensors while it moves.
#   thymio-fsm scene two_on_square
extends: square_obstacles.yaml
name: square_follower
description: square_track behind another Thymio - it stops while it sees the robot ahead, and goes on once it has gone.
params:
  go_round: 0

# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# Report §VI test 2: a deliberate 10 degree error, turning 100 degrees at every corner.
# The exit alignment (§IV) has to take out the extra 10 degrees; the report saw ~90 % good laps.
extends: square_track.yaml
name: stress_turn_100
params:
  turn_angle: 100 deg

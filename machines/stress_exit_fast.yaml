# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# Report §VI test 1: leave the red squares at 0.1 m/s instead of 0.01 m/s.
# The report measured at most 10 % good laps: at 0.1 m/s the robot moves 1 cm between two
# sensor readings, and the two sensors (2.3 cm apart) cannot resolve a small heading error.
extends: square_track.yaml
name: stress_exit_fast
params:
  exit_speed: 0.1 m/s

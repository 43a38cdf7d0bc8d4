# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# Report §IV, "without our adjustment ideas": the exit alignment and the 20 degree fallback
# are removed; the robot just creeps out of the red square until both sensors read blue.
# The report saw no more than 6-7 good laps before the turn errors piled up. The §V floor
# safety net stays.
extends: square_track.yaml
name: no_adjust
params:
  edge_reading: null
  blue_top: null
  align_gain: null
  align_hold: null
  align_settle: null
  align_rate: null
  align_time: null
  align_creep: null
  back_up_limit: null
  fallback_turn: null
snapshots: [lane_end, turn_start, floor_start]
states:
  exit:
    transitions:
      - to: forward
        when: left == blue and right == blue
        for: 2 ticks
  back_up: null
  align: null
  leave: null
  fallback_ccw: null
  fallback_cw: null

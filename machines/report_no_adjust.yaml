# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# Report §IV, "without our adjustment ideas", on the report's behaviour as written
# (machines/report_as_written.yaml): the fixed-rate rotation and the 20 degree fallback are
# removed; the robot creeps out of the red square until both sensors read blue. The report saw no
# more than 6-7 good laps before the turn errors piled up. The §V safety net stays.
extends: report_as_written.yaml
name: report_no_adjust
params:
  align_rate: null
  fallback_turn: null
snapshots: [lane_end, turn_start, floor_start]
states:
  exit:
    transitions:
      - to: forward
        when: left == blue and right == blue
  rotate_ccw: null
  rotate_cw: null
  fallback_ccw: null
  fallback_cw: null

# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# Beyond the report (§VI test 1 says 0.1 m/s exits "cannot be solved" with a Thymio): leave the
# red square at 0.1 m/s and still align, with the Thymio's two sensors at 10 Hz. Two changes:
#   1. land the turn: the last tick turns only what is left, so the turn error the alignment
#      must remove drops from ~1.4 deg (always the same way) to the wheel noise;
#   2. find the edge again: at 0.1 m/s the first blue reading comes up to 1 cm past the edge,
#      where both footprints read blue and tell nothing. Back up slowly until one sensor is
#      off blue: the two sensors then straddle the edge, and the alignment servo works as at
#      0.01 m/s.
extends: square_track.yaml
name: fast_exit
params:
  exit_speed: 0.1 m/s
  edge_speed: 0.01 m/s          # back onto the edge at the report's slow exit speed
  blue_top: null                # its exit goes by the blue class, not by raw readings
  period: 0.1 s                 # control period, for landing the turn
  min_turn_rate: 0.02 rad/s     # the landing never stalls
  turn_tolerance: 0.05 deg      # the landed last tick counts despite float rounding
states:
  turn:
    drive:
      v: 0
      w: clamp((turn_angle - turned(turn_start)) / period, min_turn_rate, turn_rate)
    transitions:
      - to: exit
        when: cos(yaw - turn_start.yaw) <= cos(turn_angle - turn_tolerance)
  exit:
    transitions:
      - to: back_up
        when: ticks_in_state <= 1 and (left == blue or right == blue)
        do: [snapshot back_start]
      - to: find_edge
        when: left == blue or right == blue
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]
  find_edge:
    description: Back slowly until a footprint is half off blue - the two then straddle the edge.
    tags: [corner]
    drive: {v: -edge_speed, w: 0}
    transitions:
      - to: align
        when: raw(left) < edge_reading or raw(right) < edge_reading or left == floor or right == floor
  leave:
    drive: {v: edge_speed, w: 0}

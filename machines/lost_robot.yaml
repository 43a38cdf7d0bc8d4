# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# Beyond the report (§VII: "if it senses 1023 on both sides for more than tot amount of time,
# it starts exploring ... in search for the coloured square"). square_track turns 0.3 rad in
# place for ever when it is far from the track, and a robot started outside the square drives
# away for ever: the one case the report says its robot cannot handle. Here, after lost_after
# seconds on the floor, the robot drives an expanding (Archimedean) spiral, whose arms are
# spiral_spacing apart, so it sweeps every point of the floor around it until a sensor sees
# the track; then it laps as square_track does.
extends: square_track.yaml
name: lost_robot
params:
  lost_after: 3 s               # on the floor this long in the safety net: lost
  spiral_start: 0.05 m          # radius of the first turn of the spiral
  spiral_spacing: 0.6 * lane_width   # distance between two arms: less than a lane, so no lane slips through
snapshots: [lane_end, turn_start, fallback_start, floor_start, back_start, floor_first]
always:
  - to: out_of_bounds
    when: left == floor and right == floor
    do: [snapshot floor_start, snapshot floor_first]
    except: [look_around, out_of_bounds, search]
states:
  # a robot that looked around once and saw nothing spirals out from where it stands, instead of
  # first driving straight off (square_track's seek) and spiralling from further away
  look_around:
    transitions:
      - to: advance
        when: left == red or right == red
        do: [snapshot lane_end]
      - to: forward
        when: left == blue or right == blue
      - to: search
        when: time_in_state >= 6.283185307179586 / floor_turn_rate
  seek: null
  out_of_bounds:
    transitions:
      - to: search
        when: t - floor_first.t >= lost_after and left == floor and right == floor
      - to: out_of_bounds
        when: turned(floor_start) >= floor_turn and left == floor and right == floor
        do: [snapshot floor_start]
      - to: forward
        when: turned(floor_start) >= floor_turn
  search:
    description: Lost - an expanding spiral until a sensor sees the track.
    # r(t) = sqrt(r0^2 + spacing * v * t / pi) keeps the arms spacing apart at constant speed v
    drive:
      v: cruise_speed
      w: cruise_speed / sqrt(spiral_start * spiral_start + spiral_spacing * cruise_speed * time_in_state / 3.141592653589793)
    transitions:
      - to: advance
        when: left == red or right == red
        do: [snapshot lane_end]
      - to: forward
        when: left == blue or right == blue

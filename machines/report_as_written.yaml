# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# The report's behaviour ("Robotics: Final Project", P. R. Masera and T. Verzegnassi, §II-§V) taken
# literally: every rule as the report states it, and nothing square_track adds. Where the report
# is silent, the comment says what was chosen and why. docs/stress.md runs the stress table with it
# beside square_track (issue 30).
name: report_as_written
description: The report's §III-§V as written - 0.2 m on, cos(z - zc) >= 0 turn, slow exit with fixed-rate rotation, 20 deg fallback, 0.3 rad safety net.

sensors: [left, right]          # §II: a left and a right ground sensor
colours:                        # §II: the readings in CoppeliaSim
  blue: 862
  red: 730
  floor: 1023
# silent: a reading is a colour within 50 of it. The report's CoppeliaSim sensors read the exact
# values; a tolerance is needed only for the profiles with noise, and 50 is square_track's
colour_tolerance: 50

params:
  cruise_speed: 0.1 m/s         # silent: §VI test 1 says other linear speeds "don't cause any problems"; square_track's
  advance: 0.2 m                # §III step 2: "above 0.2 m" from the last copy of the odometry on blue
  turn_rate: 0.5 rad/s          # silent: as square_track, a 90 deg turn in about 3 s
  # §III: the turn goes on while cos(z - zc) >= 0, so it ends at 90 deg. A param so that §VI test 2's
  # 100 deg turn is an override, as for square_track: cos(90 deg) is 0 to 6e-17, the report's rule
  turn_angle: 90 deg
  exit_speed: 0.01 m/s          # §IV: "approximately 0.01 m/s while coming out of the red" square
  # silent: §IV's rotation has no rate. 0.1 rad/s turns 0.57 deg a tick at 10 Hz, finer than the
  # turn errors it corrects (~1.4 deg); it rotates in place, as the robot "adjusts his position
  # before going on the blue lane"
  align_rate: 0.1 rad/s
  fallback_turn: 20 deg         # §IV: the 20-degree assurance turn
  floor_turn: 0.3 rad           # §V: each turn of the safety net
  floor_turn_rate: 0.5 rad/s    # silent: as square_track

snapshots: [lane_end, turn_start, fallback_start, floor_start]

limits: {v: 0.166 m/s, w: 3.5 rad/s}   # the Thymio's wheel speed limit, 16.6 cm/s

initial: forward

always:
  # §V: "once both sensors receive back 1023 ... it creates a deepcopy and rotates about 0.3
  # radiants", counter-clockwise only, armed everywhere (the report names no exception)
  - to: out_of_bounds
    when: left == floor and right == floor
    do: [snapshot floor_start]
    except: [out_of_bounds]

states:
  forward:
    description: §II - both sensors on blue, straight on; §III step 1 - the odometry copied every tick.
    drive: {v: cruise_speed, w: 0}
    transitions:
      # §III step 1: "a deepcopy of the robot's odometry is created constantly" while on blue; "when
      # sensors sense 730 ... no new command is published and therefore thymio keeps moving forward"
      - to: advance
        when: left == red or right == red
    # silent: one sensor on the floor while the other is on blue. The report publishes no command
    # then, so the robot goes on straight
    every_tick: [snapshot lane_end]

  advance:
    description: §III step 1 - on red, keep going; the last copy stays at the end of the blue lane.
    drive: {v: cruise_speed, w: 0}
    transitions:
      # §III step 2: "the distance between the thymio's odometry and deepcopy odometry with respect
      # to x or y is above 0.2 m": the larger of the two, as written
      - to: turn
        when: max(abs(x - lane_end.x), abs(y - lane_end.y)) > advance
        do: [snapshot turn_start]

  turn:
    description: §III step 2 - turn about z while cos(z - zc) >= 0.
    drive: {v: 0, w: turn_rate}
    transitions:
      - to: exit
        when: cos(yaw - turn_start.yaw) < cos(turn_angle)

  exit:
    description: §III, §IV - move very slowly towards the exit of the red square.
    drive: {v: exit_speed, w: 0}
    transitions:
      # §III step 3, §IV: "once both read 862 the robot moves forward as usual"
      - to: forward
        when: left == blue and right == blue
      # §IV: "a moment where the two sensors sense different things ... a clockwise or
      # counter-clockwise rotation is made according to the situation". The sensor on blue is the
      # one ahead, so the robot is turned towards the other side: the left on blue first means it
      # faces right of the lane, and it rotates counter-clockwise
      - to: rotate_ccw
        when: left == blue and right == red
      - to: rotate_cw
        when: right == blue and left == red
      # §IV: "for some angles the thymio cannot sense 862 on both sides": chosen, a sensor that
      # reaches the floor beside the lane instead of its blue; the 20 deg turn is away from it
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]

  rotate_ccw:
    description: §IV - the left sensor is on blue and the right on red - rotate counter-clockwise, at a fixed rate.
    drive: {v: 0, w: align_rate}
    transitions:
      - to: forward
        when: left == blue and right == blue
      # silent: the rotation brings the sensor that was ahead back onto red: square to the edge
      # with both on red, it creeps out again
      - to: exit
        when: left == red and right == red
      - to: rotate_cw
        when: right == blue and left == red
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]

  rotate_cw:
    description: §IV - the right sensor is on blue and the left on red - rotate clockwise, at a fixed rate.
    drive: {v: 0, w: -align_rate}
    transitions:
      - to: forward
        when: left == blue and right == blue
      - to: exit
        when: left == red and right == red
      - to: rotate_ccw
        when: left == blue and right == red
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]

  fallback_ccw:
    description: §IV - the 20-degree assurance turn, counter-clockwise, "using a similar method for the 90-degree one".
    drive: {v: 0, w: turn_rate}
    transitions:
      - to: exit
        when: cos(yaw - fallback_start.yaw) < cos(fallback_turn)

  fallback_cw:
    description: §IV - the 20-degree assurance turn, clockwise.
    drive: {v: 0, w: -turn_rate}
    transitions:
      - to: exit
        when: cos(yaw - fallback_start.yaw) < cos(fallback_turn)

  out_of_bounds:
    description: §V - both sensors read 1023 - turn 0.3 rad counter-clockwise; again while both still read it.
    drive: {v: 0, w: floor_turn_rate}
    transitions:
      - to: out_of_bounds
        when: cos(yaw - floor_start.yaw) < cos(floor_turn) and left == floor and right == floor
        do: [snapshot floor_start]
      # §V: "eventually it will always go back and start doing good quality laps": back to the lane
      - to: forward
        when: cos(yaw - floor_start.yaw) < cos(floor_turn)

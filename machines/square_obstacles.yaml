# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# square_track with the report's first "possible improvement" (§VII): proximity sensors, to handle
# obstacles on the road. On a lane, when the front sensors see something, the robot stops. Then,
# as go_round says, it waits until the way is clear, or it goes round the obstacle and back onto
# the middle of the lane, and carries on as square_track. Going into a corner it only waits: what
# is there is another robot turning (machines/square_follower.yaml).
#   thymio-fsm run machines/square_obstacles.yaml --track square_box              (goes round the box)
#   thymio-fsm run machines/square_obstacles.yaml --track square_box --set go_round=0   (waits for ever)
#
# The way round is by odometry, as the report's corners are (§III): creep closer, turn left 90 deg
# (towards the inside of the counter-clockwise square), step aside, turn back, drive past, turn
# right, step back onto the lane's middle, turn back to the heading the robot had when it stopped.
# Every turn lands on its target (the last tick turns only what is left, as machines/fast_exit.yaml's
# turn), and each step slows down for its last 2 cm, so the robot leaves with the heading it came
# with and on the line it left, within the wheels' noise.
extends: square_track.yaml
name: square_obstacles
description: square_track that stops for an obstacle on a lane, and goes round it or waits, as go_round says.

sensors:
  ground: [left, right]
  proximity: [front_left, front_centre_left, front_centre, front_centre_right, front_right]

params:
  go_round: {value: 1, min: 0, max: 1}   # 1: go round what blocks the lane; 0: wait until it is gone
  # a front reading above it is something ahead: 14 sigmas of the readings' noise. A wall 14 cm
  # ahead (the range) reads 1226, but a narrow thing only some rays meet reads much less (Enki's
  # model: a 5 cm box 20 cm ahead of the axle reads ~80)
  seen: 40
  near: 2700                   # a reading of 7 cm: close enough to start the way round
  approach: 7 cm               # creep at most this far towards it: from 22 cm (the reach) to 15 cm
  approach_speed: 0.02 m/s
  look_time: 1 s               # stopped this long before going round: what moves away needs no detour
  obstacle_length: 12 cm       # the longest obstacle along the lane it must go round
  # the side the robot passes at: half the obstacle's width (6 cm), half the robot's (5.5 cm) and
  # 4.5 cm to spare; within the lap judge's 20 cm of the lane's middle (its capture distance)
  sidestep: 16 cm
  # from where the way round starts, past the obstacle by the robot's half width (5.5 cm) and
  # 4.5 cm more: well before a robot on the lane's middle is out of its sight (22 cm past it).
  # Each step is measured from where it starts (dist of a snapshot): the robot drives straight in it
  near_gap: 15 cm              # the axle's distance to the obstacle at a near reading (7 + 7.95 cm)
  pass_margin: 10 cm
  pass_length: near_gap + obstacle_length + pass_margin
  quarter_turn: 90 deg         # each turn of the way round
  detour_speed: 0.05 m/s
  period: 0.1 s                # control period, for landing each turn and step
  min_turn_rate: 0.02 rad/s    # a landing never stalls
  # each step ends at its length within a tick's travel: the last 2 cm at 5 mm/s (0.5 mm a tick)
  landing: 2 cm
  landing_speed: 5 mm/s
  turn_tolerance: 0.05 deg     # a landed turn counts despite float rounding
  step_tolerance: 0.5 mm

snapshots: [lane_end, turn_start, fallback_start, floor_start, back_start, blocked_at, detour_start, aside_at, in_at]

always:
  # square_track's §V safety net, not armed on the way round: there the sensors read the floor on purpose
  - to: out_of_bounds
    when: left == floor and right == floor
    do: [snapshot floor_start]
    except: [look_around, seek, out_of_bounds, blocked, approach, step_aside, side_out, turn_parallel, pass_by, turn_in,
             side_in, turn_back]

states:
  forward:
    transitions:
      - to: advance
        when: left == red or right == red
      - to: blocked
        when: max(max(front_left, front_centre_left), max(front_centre, max(front_centre_right, front_right))) > seen
        do: [snapshot blocked_at]

  advance:
    transitions:
      - to: turn
        when: dist(lane_end) >= advance
        do: [snapshot turn_start]
      # another robot still in the corner: a robot turning in place sweeps 8 cm round its axle
      - to: held
        when: max(max(front_left, front_centre_left), max(front_centre, max(front_centre_right, front_right))) > seen

  held:
    description: Something ahead in the corner (another robot) - wait until it has gone, then go on into it.
    tags: [corner]
    drive: {v: 0, w: 0}
    transitions:
      - to: advance
        when: max(max(front_left, front_centre_left), max(front_centre, max(front_centre_right, front_right))) <= seen
        for: 1 s

  blocked:
    description: Something ahead on the lane - stop; wait until it is gone, or go round it.
    tags: [lane]
    drive: {v: 0, w: 0}
    transitions:
      - to: forward
        when: max(max(front_left, front_centre_left), max(front_centre, max(front_centre_right, front_right))) <= seen
        for: 1 s                  # the way clear this long
      - to: approach
        when: go_round == 1 and time_in_state >= look_time

  approach:
    description: Creep up to the obstacle, so that the way round is short and stays clear of where laps are judged.
    tags: [lane]
    drive: {v: approach_speed, w: 0}
    transitions:
      - to: step_aside
        when: max(max(front_left, front_centre_left), max(front_centre, max(front_centre_right, front_right))) >= near or dist(blocked_at) >= approach
        do: [snapshot detour_start]

  step_aside:
    description: Turn 90 deg left of the lane, landing on the angle.
    drive:
      v: 0
      w: clamp((quarter_turn - turned(detour_start)) / period, min_turn_rate, turn_rate)
    transitions:
      - to: side_out
        when: turned(detour_start) >= quarter_turn - turn_tolerance

  side_out:
    description: Step aside, off the lane, by sidestep (it turned in place where the way round began).
    drive:
      v: if(dist(detour_start) < sidestep - landing, detour_speed, landing_speed)
      w: 0
    transitions:
      - to: turn_parallel
        when: dist(detour_start) >= sidestep - step_tolerance

  turn_parallel:
    description: Turn back to the lane's heading.
    drive:
      v: 0
      w: -clamp(turned(detour_start) / period, min_turn_rate, turn_rate)
    transitions:
      - to: pass_by
        when: turned(detour_start) <= turn_tolerance
        do: [snapshot aside_at]

  pass_by:
    description: Drive past the obstacle, beside the lane.
    drive:
      v: if(dist(aside_at) < pass_length - landing, cruise_speed, landing_speed)
      w: 0
    transitions:
      - to: turn_in
        when: dist(aside_at) >= pass_length - step_tolerance

  turn_in:
    description: Turn 90 deg right, towards the lane.
    drive:
      v: 0
      w: -clamp((quarter_turn + turned(detour_start)) / period, min_turn_rate, turn_rate)
    transitions:
      - to: side_in
        when: turned(detour_start) <= -quarter_turn + turn_tolerance
        do: [snapshot in_at]

  side_in:
    description: Step back onto the lane's middle, as far as it stepped aside.
    drive:
      v: if(dist(in_at) < sidestep - landing, detour_speed, landing_speed)
      w: 0
    transitions:
      - to: turn_back
        when: dist(in_at) >= sidestep - step_tolerance

  turn_back:
    description: Turn back to the heading the robot stopped with, and carry on along the lane.
    drive:
      v: 0
      w: clamp(-turned(detour_start) / period, min_turn_rate, turn_rate)
    transitions:
      - to: forward
        when: turned(detour_start) >= -turn_tolerance

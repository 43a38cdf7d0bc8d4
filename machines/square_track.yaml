# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# The report's square-track follower ("Robotics: Final Project", P. R. Masera and T. Verzegnassi, §II-§V):
# a Thymio II laps a square of blue lanes with red corner squares, counter-clockwise,
# with nothing but its two ground sensors and odometry.
#
# Where this machine departs from the report's literal rule, the comment says so and why.
name: square_track
description: Report behaviour - forward on blue, 0.2 m into red, 90 deg turn, slow exit with alignment, floor safety net.

sensors: [left, right]          # report §II: index 0 = left, 1 = right
colours:                        # report §II: raw readings in CoppeliaSim (its green, unused here, is left out)
  blue: 862
  red: 730
  floor: 1023
colour_tolerance: 50            # a reading within 50 of a colour is that colour (nearest wins)

# A new circuit needs --set lane_width=...; a new floor needs only its colours (--set blue=800 ...):
# every param that depends on them is derived from them.
params:
  lane_width: {value: 25 cm, min: 5 cm, max: 60 cm}              # the track's lanes (and corner squares)
  sensor_lead: 7.2 cm           # the ground sensors are 7.2 cm ahead of the axle (Enki Thymio2.cpp)
  cruise_speed: {value: 0.1 m/s, min: 0.02 m/s, max: 0.166 m/s}   # speed on blue; the report gives none (§VI: "other speeds ... no problems")
  # report §III step 2: go 0.2 m past the last all-blue snapshot. The snapshot is where the sensors,
  # 7.2 cm ahead, met red: half a lane on, the axle is at the corner's centre (19.7 cm on 25 cm lanes)
  advance: {value: lane_width / 2 + sensor_lead, min: 0.05 m, max: 0.4 m}
  turn_rate: {value: 0.5 rad/s, min: 0.1 rad/s, max: 3 rad/s}     # report gives none; 0.5 rad/s turns 90 deg in ~3 s
  turn_angle: {value: 90 deg, min: 45 deg, max: 135 deg}         # report §III; stress_turn_100.yaml makes it 100 deg (§VI test 2)
  exit_speed: {value: 0.01 m/s, min: 0.001 m/s, max: 0.166 m/s} # report §IV: leave the red square "extremely slowly"
  edge_reading: (red + blue) / 2                # half-way from red to blue: the corner's exit edge
  blue_top: blue + (floor - blue) / 3           # a reading above it is partly floor, not the lane's edge
  align_gain: 0.003 rad/s       # per count of raw(left) - raw(right), while the robot squares up
  align_hold: 4 s               # the full gain this long: about twice the servo's time constant at the edge (~1.8 s)
  align_settle: 1.5 s           # then the gain falls as 1 / (1 + t / align_settle), averaging the reading noise
  align_rate: 0.3 rad/s         # fastest alignment rotation
  align_time: 12 s              # 8 s of falling gain average the reading noise to ~0.3 deg
  back_up_limit: 0.97 * sensor_lead   # at most this far in reverse, looking for red: within the sensors' lead
  align_creep: 0.5 mm/s         # creep while aligning: with point sensors the edge keeps re-triggering the rotation
  fallback_turn: 20 deg         # report §IV: the assurance turn
  floor_turn: 0.3 rad           # report §V: each safety-net turn
  floor_turn_rate: 0.5 rad/s

snapshots: [lane_end, turn_start, fallback_start, floor_start, back_start]

limits: {v: 0.166 m/s, w: 3.5 rad/s}   # the Thymio's wheel speed limit, 16.6 cm/s

initial: look_around
reload_state: look_around       # after a hot reload that removed the running state: look for the track again

always:
  # report §V safety net: both sensors on the floor -> snapshot, then turn 0.3 rad counter-clockwise.
  # Not armed in 'seek': armed before the track was ever seen it spins a robot that starts off
  # the track in place for ever (a departure from the report, which arms it from the start).
  - to: out_of_bounds
    when: left == floor and right == floor
    do: [snapshot floor_start]
    except: [look_around, seek, out_of_bounds]

# tags say what a state is for (lane, corner, turn): the stress statistics find turns and corner
# exits by them; they change nothing in the behaviour
states:
  look_around:
    description: Start-up - turn once in place, looking for the track, before driving off to seek it.
    # Departure: a robot started beside the track with both sensors on the floor finds it this way
    # (its sensors sweep a 7.2 cm circle), as the report's safety net would; but, unlike the safety
    # net armed from the start, it gives up after one turn instead of spinning for ever far from it.
    drive: {v: 0, w: floor_turn_rate}
    transitions:
      - to: advance
        when: left == red or right == red
        do: [snapshot lane_end]
      - to: forward
        when: left == blue or right == blue
      - to: seek
        when: time_in_state >= 6.283185307179586 / floor_turn_rate

  seek:
    description: Start-up - drive straight until a sensor first sees the track.
    drive: {v: cruise_speed, w: 0}
    transitions:
      - to: advance
        when: left == red or right == red
        do: [snapshot lane_end]
      - to: forward
        when: left == blue or right == blue

  forward:
    description: Report §II - both sensors on blue, drive straight; §III step 1 - keep the lane-end snapshot fresh.
    tags: [lane]
    drive: {v: cruise_speed, w: 0}
    every_tick: [snapshot lane_end]
    transitions:
      - to: advance
        when: left == red or right == red

  advance:
    description: Report §III step 1 - on red, keep going; the last blue snapshot stays behind.
    tags: [corner]
    drive: {v: cruise_speed, w: 0}
    transitions:
      # report §III step 2: "the distance ... with respect to x or y is above 0.2 m". On its
      # axis-aligned square that is the distance driven; dist() is the same on a lane at any angle
      - to: turn
        when: dist(lane_end) >= advance
        do: [snapshot turn_start]

  turn:
    description: Report §III step 2 - turn counter-clockwise until cos(yaw - snapshot yaw) reaches cos(turn angle).
    tags: [corner, turn]
    # The report's rule as written: full rate, checked once a tick, so it stops up to turn_rate x
    # period past the angle by odometry: 2.9 deg at 10 Hz, always the same way. On the report's ROS
    # odometry (100 Hz, stamped: sim/robots/thymio2_point.yaml) the true stop errs by a few tenths
    # of a degree either way (§IV). The exit alignment below takes that out; machines/fast_exit.yaml
    # lands the turn instead.
    drive: {v: 0, w: turn_rate}
    transitions:
      - to: exit
        when: cos(yaw - turn_start.yaw) <= cos(turn_angle)

  exit:
    description: Report §IV - creep out of the red square towards the blue lane.
    tags: [corner]
    drive: {v: exit_speed, w: 0}
    transitions:
      # the alignment needs the sensors to meet the red-to-blue edge; if the turn ended with a
      # sensor already on blue (the robot entered the corner off-centre), back up first
      - to: back_up
        when: ticks_in_state <= 1 and (left == blue or right == blue)
        do: [snapshot back_start]
      # report §IV: the first sensor to reach the edge tells the heading error; stop there and align.
      # 'the edge' is a reading half-way from red to blue: a footprint centred on the edge, where a
      # footprint's reading changes fastest with its position (point sensors jump straight across)
      - to: align
        when: edge_reading <= raw(left) <= blue_top or edge_reading <= raw(right) <= blue_top
      # report §IV fallback: a sensor on the floor means alignment cannot work; turn 20 deg away from it
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]

  back_up:
    description: Departure from the report - reverse slowly until both sensors are back on red.
    tags: [corner]
    drive: {v: -exit_speed, w: 0}
    transitions:
      # 1 s more once both read red: 1 cm of room, so the next tick's creep cannot reach blue at once
      - to: exit
        when: left == red and right == red
        for: 1 s
      # never reverse far, nor off the track: the axle must stay within the sensors' 7.2 cm reach
      # of the track, or the §V safety net, turning in place, could never find it again
      - to: leave
        when: dist(back_start) >= back_up_limit or left == floor or right == floor

  align:
    description: Report §IV - rotate clockwise or counter-clockwise, according to which sensor reads bluer.
    tags: [corner]
    # Departure: the report rotates at a fixed rate until both sensors read blue. With reading
    # noise sigma 10, a 2 deg heading error moves the two readings apart by about as much as the
    # noise, and a fixed-rate rotation started by one noisy reading goes the wrong way. Here the
    # robot stops on the edge and rotates in proportion to raw(left) - raw(right): the two
    # footprints straddle the edge, so the difference is zero exactly when the robot is square
    # to it. After align_hold the gain falls with time, so late readings move the heading less
    # and the noise averages out: the long lanes of a rectangle need the heading to ~0.3 deg.
    drive:
      v: align_creep
      w: clamp(align_gain * (raw(left) - raw(right)) / (1 + max(0, time_in_state - align_hold) / align_settle), -align_rate, align_rate)
    transitions:
      - to: leave
        when: time_in_state >= align_time
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]

  leave:
    description: Report §IV - once aligned, creep on; both sensors on blue -> forward as usual.
    tags: [corner]
    drive: {v: exit_speed, w: 0}
    transitions:
      # departure: 'for: 2 ticks' asks for a confident both-blue; one noisy reading at the edge is not enough
      - to: forward
        when: left == blue and right == blue
        for: 2 ticks
      - to: align
        when: (left == blue and right == red) or (left == red and right == blue)
        for: 2 ticks
      - to: fallback_cw
        when: left == floor
        do: [snapshot fallback_start]
      - to: fallback_ccw
        when: right == floor
        do: [snapshot fallback_start]

  fallback_ccw:
    description: Report §IV - the 20 degree assurance turn, counter-clockwise, then try the exit again.
    tags: [corner]
    drive: {v: 0, w: turn_rate}
    transitions:
      - to: exit
        when: turned(fallback_start) >= fallback_turn

  fallback_cw:
    description: Report §IV - the 20 degree assurance turn, clockwise, then try the exit again.
    tags: [corner]
    drive: {v: 0, w: -turn_rate}
    transitions:
      - to: exit
        when: turned(fallback_start) <= -fallback_turn

  out_of_bounds:
    description: Report §V - both sensors read the floor; turn 0.3 rad counter-clockwise, again while still off.
    drive: {v: 0, w: floor_turn_rate}
    transitions:
      - to: out_of_bounds
        when: turned(floor_start) >= floor_turn and left == floor and right == floor
        do: [snapshot floor_start]
      - to: forward
        when: turned(floor_start) >= floor_turn

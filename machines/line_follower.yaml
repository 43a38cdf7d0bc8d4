# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# The classic two-sensor Thymio line follower, beyond the report: a dark line on a light floor
# (sim/tracks/oval.yaml, figure8.yaml), followed with the same two ground sensors. The robot
# steers towards the darker sensor in proportion to the difference of the two readings; it
# remembers which sensor last saw the line darker, and when both lose it, it turns that way to
# find it again. At start-up it looks left, then right, before driving off.
#
# A new floor needs only its colours (--set black=... --set white=...): the steering gain is
# derived from the floor's contrast.
name: line_follower
description: Two-sensor line follower - steer towards the darker sensor; search where the line was last seen.

sensors: [left, right]
colours:
  black: 76                     # Enki's Thymio II over black paper (sim/physics/enki_sensor.py)
  white: 938                    # ... and over white paper
colour_tolerance: 300           # readings between the classes (a sensor half over the line's edge) are neither

params:
  cruise_speed: {value: 0.1 m/s, min: 0.02 m/s, max: 0.166 m/s}
  steer_rate: 4 rad/s           # the rotation a full black-to-white difference asks for
  steer_max: 2 rad/s            # the fastest steering rotation
  steer_gain: steer_rate / (white - black)        # per count of raw(right) - raw(left)
  side_margin: (white - black) / 10               # a reading this much darker tells where the line is
  line_seen: white - side_margin                  # a reading below it has some of the line under the sensor
  search_rate: 1.5 rad/s        # turning in place to find the line again
  look_angle: 90 deg            # start-up: look this far to each side

snapshots: [look_start]

initial: look_left

states:
  look_left:
    description: Start-up - turn left up to look_angle, looking for the line.
    on_enter: [snapshot look_start]
    drive: {v: 0, w: search_rate}
    transitions:
      - to: follow_left
        when: raw(left) < line_seen or raw(right) < line_seen
      - to: look_right
        when: turned(look_start) >= look_angle

  look_right:
    description: Start-up - turn right, past the start heading, up to look_angle on the other side.
    drive: {v: 0, w: -search_rate}
    transitions:
      - to: follow_right
        when: raw(left) < line_seen or raw(right) < line_seen
      - to: wander
        when: turned(look_start) <= -look_angle

  wander:
    description: Nothing in reach - drive straight until a sensor sees the line.
    drive: {v: cruise_speed, w: 0}
    transitions:
      - to: follow_left
        when: left == black or right == black

  follow_left:
    description: On the line, the left sensor last saw it darker - steer towards the darker sensor.
    drive:
      v: cruise_speed
      w: clamp(steer_gain * (raw(right) - raw(left)), -steer_max, steer_max)
    transitions:
      - to: search_left
        when: left == white and right == white
        for: 2 ticks            # both sensors white on two readings: the line is lost
      - to: follow_right
        when: raw(right) < raw(left) - side_margin

  follow_right:
    description: On the line, the right sensor last saw it darker - the same steering.
    drive:
      v: cruise_speed
      w: clamp(steer_gain * (raw(right) - raw(left)), -steer_max, steer_max)
    transitions:
      - to: search_right
        when: left == white and right == white
        for: 2 ticks            # both sensors white on two readings: the line is lost
      - to: follow_left
        when: raw(left) < raw(right) - side_margin

  search_left:
    description: Lost, last seen on the left - turn left in place until a sensor finds it.
    drive: {v: 0, w: search_rate}
    transitions:
      - to: follow_left
        when: left == black or right == black

  search_right:
    description: Lost, last seen on the right - turn right in place until a sensor finds it.
    drive: {v: 0, w: -search_rate}
    transitions:
      - to: follow_right
        when: left == black or right == black

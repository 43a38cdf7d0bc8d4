# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# The Thymio firmware's own line follower (aseba-target-thymio2, mode.c, tick_line), as its
# Python port in thymio-behaviors 0.0.3 (LineFollowingBehavior) runs it: a dark line on a light
# floor, read as prox.ground.delta, at the firmware's 50 Hz. tests/reference/test_firmware_line.py
# holds this machine to the port, tick by tick, on every backend.
#
# - Each sensor is black or white with hysteresis: below black_level it turns black, above
#   white_level white, and in between it stays as it was.
# - Both black: straight on. One white: turn towards the black one on one wheel. Both white: the
#   line is lost; spin towards where it was seen last (or clockwise if it was straight ahead).
# - Backward + forward pressed: black_level becomes the two readings' mean + 150, and the robot
#   stops while they are held. Left + right: white_level becomes their mean - 150 (50 below a mean
#   of 150). Pressing all four calibrates both and drives on, as the firmware does.
# - The top LED pulses green-blue; the circle shows the direction (nothing new while it is lost).
name: firmware_line
description: The Thymio firmware's line follower (tick_line) - hysteresis per sensor, lost-line search, button calibration, LEDs.

rate: 50 Hz
sensors:
  ground: [left, right]
  ground_value: delta
  buttons: [backward, forward, left, right]

params:
  line_speed: 300 motor          # the firmware's SPEED_LINE

# each variable's bounds are the values its writes can give; on the Aseba VM they are its range
vars:
  black_level: {value: 300, min: 150, max: 1173}   # a reading below it is black (calibrated with backward + forward)
  white_level: {value: 600, min: 0, max: 873}      # above it, white (calibrated with left + right)
  left_white: {value: 0, min: 0, max: 1}           # each sensor's colour, 1 white or 0 black, as the hysteresis left it
  right_white: {value: 0, min: 0, max: 1}
  # where the line is: 0 under the robot, 1 to the right, -1 to the left; lost: 2 last seen right,
  # -2 last seen left, 10 lost from straight ahead (the firmware's DIR_* values)
  dir: {value: 0, min: -2, max: 10}
  shown: {value: 99, min: -2, max: 99}             # the direction the circle LEDs show (99: none; they start off)
  pulse: {value: 0, min: -127, max: 41}            # the body colour's pulse: up 1 a tick to 41, then from -127 back up

initial: following

states:
  following:
    description: Follow the line, or look for it where it was last seen.
    drive:
      left: if(dir == -1, 0, if(dir == -2, -1, 1)) * line_speed
      right: if(dir == 1, 0, if(dir == 2 or dir == 10, -1, 1)) * line_speed
    every_tick:
      - set pulse = if(pulse > 40, -127, pulse + 1)
      - set black_level = if(button_backward and button_forward, (raw(left) + raw(right)) / 2 + 150, black_level)
      - set white_level = if(button_left and button_right, if((raw(left) + raw(right)) / 2 < 150, 200, (raw(left) + raw(right)) / 2) - 150, white_level)
      - set left_white = if(raw(left) > white_level, 1, if(raw(left) < black_level, 0, left_white))
      - set right_white = if(raw(right) > white_level, 1, if(raw(right) < black_level, 0, right_white))
      - set dir = if(left_white == 0 and right_white == 0, 0, if(right_white == 0, 1, if(left_white == 0, -1, if(dir > 0, 2, if(dir < 0, -2, 10)))))
      - set shown = if(dir == 10, shown, dir)
    leds:
      top: [0, "if(pulse > 0, pulse, -pulse / 4)", "if(pulse > 0, pulse, -pulse / 4)"]
      circle: ["if(shown == 0, 32, 0)", "if(shown == 1, 32, 0)", "if(shown == 2, 32, 0)", "if(shown == 1, 32, 0)",
               "if(shown == 0, 32, 0)", "if(shown == -1, 32, 0)", "if(shown == -2, 32, 0)", "if(shown == -1, 32, 0)"]
    transitions:
      - to: calibrating
        when: button_backward and button_forward and not (button_left and button_right)
    tags: [lane]

  calibrating:
    description: Backward + forward held - stop and take the readings as the black level.
    every_tick:
      - set pulse = if(pulse > 40, -127, pulse + 1)
      - set black_level = (raw(left) + raw(right)) / 2 + 150
      - set shown = 99
    leds:
      top: [0, "if(pulse > 0, pulse, -pulse / 4)", "if(pulse > 0, pulse, -pulse / 4)"]
      circle: [0, 0, 0, 0, 0, 0, 0, 0]
    transitions:
      - to: following
        when: not (button_backward and button_forward) or (button_left and button_right)

# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
#
# The Thymio firmware's explorer (aseba-target-thymio2, mode.c, tick_explorer), as its Python port
# in thymio-behaviors 0.0.3 (ExplorerBehavior) runs it, at the firmware's 50 Hz and with the port's
# default threshold. tests/reference/test_explorer.py holds this machine to the port, tick by
# tick, on every backend.
#
# - Forwards, each wheel slows by a weighted sum of the five front proximity readings, so the
#   robot turns away from what it sees (weights 1 2 3 2 1 for both wheels, -4 -3 0 3 4 for the
#   difference); backwards, each wheel by one rear reading.
# - Forward and backward change the speed by 50 motor units a tick, from -300 to 500.
# - A ground reading below 130 (a cliff, or no floor) stops both wheels and lights the bottom red.
# - The top LED pulses yellow; one light runs round the circle, fading into the next.
name: explorer
description: The Thymio firmware's explorer (tick_explorer) - obstacle avoidance by weighted proximity, speed buttons, cliff stop, LEDs.

rate: 50 Hz
sensors:
  ground: [left, right]
  ground_value: delta
  proximity: [front_left, front_centre_left, front_centre, front_centre_right, front_right, back_left, back_right]
  buttons: [forward, backward]

params:
  motor_unit: 1 motor            # the wheels' targets are whole motor units, as the firmware's
  target_limit: 600              # the port's clip_speed
  cliff: 130                     # check_grounds: a delta below it is no floor
  speed_step: 50                 # a button's change of speed, each tick it is held
  forward_damping: 16000         # (weighted sum) * speed / 16000: the firmware's avoidance gain
  backward_damping: 300          # rear reading * speed / 300 when reversing

# the port clips each wheel at 600 motor units, past the default limit of 500: limits that never bind
# (600 units are 0.1992 m/s; the widest turn, 600 against -600, is 4.26 rad/s)
limits: {v: 0.2 m/s, w: 4.3 rad/s}

# each variable's bounds are the values its writes can give
vars:
  speed: {value: 150, min: -300, max: 500}   # motor units: the firmware's explorer speed
  pulse: {value: 0, min: -127, max: 41}      # the top LED's pulse, after this tick's step
  ring: {value: 0, min: 0, max: 254}         # the running light: 256 steps round the circle, 2 a tick
  octant: {value: 0, min: 0, max: 7}         # the circle LED the light is on: ring / 32, rounded down

initial: exploring

states:
  exploring:
    description: Avoid what the proximity sensors see, at the speed the buttons set; stop at a cliff.
    every_tick:
      - set pulse = if(pulse > 40, -128, pulse) + 1
      - set ring = (ring + 2) % 256
      - set octant = (ring - ring % 32) / 32
      - set speed = if(button_forward, min(500, speed + speed_step), speed)
      - set speed = if(button_backward, max(-300, speed - speed_step), speed)
    drive:
      left: "if(raw(left) < cliff or raw(right) < cliff, 0,
              clamp(round_down(if(speed >= 0,
                             speed - ((front_left + 2 * front_centre_left + 3 * front_centre + 2 * front_centre_right + front_right)
                                      + (-4 * front_left - 3 * front_centre_left + 3 * front_centre_right + 4 * front_right)) * speed / forward_damping,
                             speed - back_right * speed / backward_damping)),
                    -target_limit, target_limit)) * motor_unit"
      right: "if(raw(left) < cliff or raw(right) < cliff, 0,
               clamp(round_down(if(speed >= 0,
                              speed - ((front_left + 2 * front_centre_left + 3 * front_centre + 2 * front_centre_right + front_right)
                                       - (-4 * front_left - 3 * front_centre_left + 3 * front_centre_right + 4 * front_right)) * speed / forward_damping,
                              speed - back_left * speed / backward_damping)),
                     -target_limit, target_limit)) * motor_unit"
    leds:
      top: ["if(pulse > 0, pulse, -pulse / 4)", "if(pulse > 0, pulse, -pulse / 4)", 0]
      bottom_left: ["if(raw(left) < cliff or raw(right) < cliff, 32, 0)", 0, 0]
      bottom_right: ["if(raw(left) < cliff or raw(right) < cliff, 32, 0)", 0, 0]
      circle: ["if(octant == 0, 32, if(octant == 1, 32 - ring % 32, if(octant == 7, ring % 32, 0)))",
               "if(octant == 1, 32, if(octant == 2, 32 - ring % 32, if(octant == 0, ring % 32, 0)))",
               "if(octant == 2, 32, if(octant == 3, 32 - ring % 32, if(octant == 1, ring % 32, 0)))",
               "if(octant == 3, 32, if(octant == 4, 32 - ring % 32, if(octant == 2, ring % 32, 0)))",
               "if(octant == 4, 32, if(octant == 5, 32 - ring % 32, if(octant == 3, ring % 32, 0)))",
               "if(octant == 5, 32, if(octant == 6, 32 - ring % 32, if(octant == 4, ring % 32, 0)))",
               "if(octant == 6, 32, if(octant == 7, 32 - ring % 32, if(octant == 5, ring % 32, 0)))",
               "if(octant == 7, 32, if(octant == 0, 32 - ring % 32, if(octant == 6, ring % 32, 0)))"]

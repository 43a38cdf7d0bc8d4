# Thymio II as the report ran it in CoppeliaSim through ROS: point ground sensors, no reading noise,
# wheels as Enki, and the controller and its odometry as the ROS Thymio driver gives them (issue 14).
name: thymio2_point
wheel_base: 9.4 cm                 # Enki Thymio2.cpp
max_wheel_speed: 16.6 cm/s         # motor target 500 x 0.332 mm/s
ground_sensors:                    # index 0 = left (Enki, ros-aseba URDF)
  - {name: left, x: 7.2 cm, y: 1.15 cm}
  - {name: right, x: 7.2 cm, y: -1.15 cm}
footprint: point                   # CoppeliaSim and Webots read a single ray
footprint_sigma: 0.4 cm
footprint_window: 2 cm
sensor_noise: 0                    # CoppeliaSim adds none unless asked
sensor_rate: 10                    # Hz, the prox event rate of the firmware
wheel_noise: 0.027                 # Enki DifferentialWheeled: uniform +-2.7 % per wheel per step
odometry: commanded                # the robot believes its wheels turn as commanded
# The report's node reacts to the messages it subscribes to (§II: "handled as an Event to which we
# subscribe"). The ROS Thymio driver (ros-aseba thymio_driver) publishes odometry on every motor event,
# 100 Hz, so the turn's stop rule (§III) is checked at 100 Hz, not at the 10 Hz of the ground readings.
control_rate: 100                  # Hz; the ground sensors still read at sensor_rate
# The driver integrates each wheel-speed message over the time since the last one, taken from the
# messages' ROS stamps, so an interval is off by the difference of two stamp errors: a turn's odometry
# errs by turn rate x (last stamp error - first), either way. Calibrated on the no-adjustment row
# (report §IV: "no more than 6/7 good quality laps"), the one number fitted here: docs/stress.md.
odometry_jitter: 11 ms
outline:                           # Enki hull: front arc of radius 8 cm spanning y = +-5.5 cm, flat back at x = -3 cm
  - [-3 cm, -5.5 cm]
  - [5.81 cm, -5.5 cm]
  - [7.0 cm, -3.9 cm]
  - [7.7 cm, -2.0 cm]
  - [8.0 cm, 0 cm]
  - [7.7 cm, 2.0 cm]
  - [7.0 cm, 3.9 cm]
  - [5.81 cm, 5.5 cm]
  - [-3 cm, 5.5 cm]

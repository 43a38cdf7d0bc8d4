# Thymio II, Enki-like: Enki's Thymio2 model and the firmware's rates (each source beside its line). Its sensor is a
# linear Gaussian blur of the floor, not Enki's response (so it reads the report's colours, floor 1023, as painted):
# thymio2_enki is exact. The default profile, within 5 points of real Enki on every stress row (docs/fidelity.md).
name: thymio2
wheel_base: 9.4 cm                 # Enki Thymio2.cpp
max_wheel_speed: 16.6 cm/s         # motor target 500 x 0.332 mm/s
ground_sensors:                    # index 0 = left (Enki, ros-aseba URDF)
  - {name: left, x: 7.2 cm, y: 1.15 cm}
  - {name: right, x: 7.2 cm, y: -1.15 cm}
footprint: gaussian                # Enki: 2 x 2 cm window, Gaussian weight sigma 0.4 cm
footprint_sigma: 0.4 cm
footprint_window: 2 cm
sensor_noise: 10                   # Enki: additive Gaussian, sigma 10
sensor_rate: 10                    # Hz, the prox event rate of the firmware
wheel_noise: 0.027                 # Enki DifferentialWheeled: uniform +-2.7 % per wheel per step
odometry: commanded                # the robot believes its wheels turn as commanded
actuation_delay: 1                 # Enki applies a new wheel target from the next physics step on (10 ms). Without it
                                   #   the fast exits were 12-15 points better than Enki's (issue 30, docs/stress.md)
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

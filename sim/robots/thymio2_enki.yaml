# Thymio II as Enki models it, exactly (issue 14; checked against python3-enki2 in
# tests/sim/test_enki.py): what differs from thymio2 is the sensor and the actuation.
name: thymio2_enki
wheel_base: 9.4 cm                 # Enki Thymio2.cpp
max_wheel_speed: 16.6 cm/s         # motor target 500 x 0.332 mm/s
ground_sensors:                    # index 0 = left (Enki, ros-aseba URDF)
  - {name: left, x: 7.2 cm, y: 1.15 cm}
  - {name: right, x: 7.2 cm, y: -1.15 cm}
footprint: enki                    # Enki's grid: 9 x 9 points 0.25 cm apart, world-aligned, Gaussian sigma 0.4 cm,
footprint_sigma: 0.4 cm            #   then 884 / (1 + exp(-9 (g - 0.44))) + 60 of the grey level g (sim/physics/enki_sensor.py)
footprint_window: 2 cm
sensor_noise: 10                   # Enki: additive Gaussian, sigma 10
sensor_rate: 10                    # Hz, the prox event rate of the firmware
wheel_noise: 0.027                 # Enki DifferentialWheeled: uniform +-2.7 % per wheel per step
odometry: commanded                # the robot believes its wheels turn as commanded
actuation_delay: 1                 # Enki applies a new wheel target from the next physics step on (10 ms)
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

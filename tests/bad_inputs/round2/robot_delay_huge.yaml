# a delay of 10^8 physics steps (it drove a good lap: capped at one tick)
name: wide
wheel_base: 9.4 cm
max_wheel_speed: 16.6 cm/s
ground_sensors:
  - {name: left, x: 7.2 cm, y: 1.15 cm}
  - {name: right, x: 7.2 cm, y: -1.15 cm}
footprint: gaussian
footprint_sigma: 0.4 cm
footprint_window: 2 cm
actuation_delay: 100000000
sensor_noise: 10
sensor_rate: 10
wheel_noise: 0.027
odometry: commanded

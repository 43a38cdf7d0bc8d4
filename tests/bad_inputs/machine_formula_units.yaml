params:
  lane_width: 25 cm
  speed: 0.1 m/s
  advance: lane_width + speed
states:
  s: {drive: {v: speed, w: 0}, transitions: [{to: s, when: x > advance}]}

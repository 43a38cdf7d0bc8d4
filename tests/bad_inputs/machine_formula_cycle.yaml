params:
  a: b * 2
  b: a / 2
states:
  s: {drive: {v: a, w: b}, terminal: true}

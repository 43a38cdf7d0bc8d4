states:
  s:
    transitions: [{to: s, when: left == rde}]

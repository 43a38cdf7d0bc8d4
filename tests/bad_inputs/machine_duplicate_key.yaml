states:
  s: {terminal: true}
  s: {terminal: true}

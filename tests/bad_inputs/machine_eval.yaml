states:
  s: {drive: {v: "__import__('os').system('true')", w: 0}, terminal: true}

kind: circle

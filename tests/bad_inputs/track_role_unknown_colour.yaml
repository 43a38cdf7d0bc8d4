kind: square
roles: {lane: cyan}

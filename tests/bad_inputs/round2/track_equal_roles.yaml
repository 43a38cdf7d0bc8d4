kind: square
roles: {lane: blue, corner: blue, floor: floor}

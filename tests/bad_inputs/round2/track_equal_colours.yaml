kind: square
colours: {blue: 862, red: 862, floor: 1023}

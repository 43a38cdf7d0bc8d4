kind: square
colours: {'#0000ff': 862}

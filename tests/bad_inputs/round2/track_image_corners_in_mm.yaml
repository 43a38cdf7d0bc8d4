# corners in millimetres written as metres: they land metres off the 0.6 x 0.4 m image
kind: image
image: band.png
resolution: 2 mm
colours: {blue: 862, red: 730, floor: 1023}
pixels: {'#3050f0': blue, '#ffffff': floor}
lane_width: 5 cm
corners: [[-200, -100], [200, -100], [200, 100], [-200, 100]]

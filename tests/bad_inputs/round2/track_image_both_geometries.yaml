kind: image
image: band.png
resolution: 2 mm
colours: {blue: 862, floor: 1023}
pixels: {'#3050f0': blue, '#ffffff': floor}
corners: [[-0.2 m, -0.1 m], [0.2 m, -0.1 m], [0.2 m, 0.1 m], [-0.2 m, 0.1 m]]
segments: [{straight: 1 m}]

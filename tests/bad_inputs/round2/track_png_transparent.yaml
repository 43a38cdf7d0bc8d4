kind: image
image: transparent.png
resolution: 2 mm
colours: {blue: 862, floor: 1023}
pixels: {'#3050f0': blue, '#ffffff': floor}

# a PNG of a few bytes whose header claims 100000 x 100000 pixels
kind: image
image: huge_header.png
resolution: 2 mm
colours: {blue: 862, floor: 1023}
pixels: {'#3050f0': blue, '#ffffff': floor}

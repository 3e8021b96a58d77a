# The RoboCup Standard Platform League field of today, 9.00 m x 6.00 m (lines as in the SPL rules:
# halfway line, centre circle of 0.75 m radius, penalty areas 1.65 m x 4.00 m, goal areas
# 0.60 m x 2.20 m), with 20 beacons on its border every 1.50 m, going round counter-clockwise
# from the corner (0, 0). Six colours, two used four times and four three times, arranged so that
# no symmetry of the field (left-right mirror, bottom-up mirror, half turn) maps the colouring onto
# itself, not even with the colours renamed (18 of the 20 beacons change colour under each), and so
# that every ordered pair of neighbours along the border is different.
# The camera for this field sees across it: scope L = 6 m (the map format holds no camera; give it
# as the camera parameter, `make_bag --camera.L 6`, `sim_node -p camera.L:=6.0`; a bag records it
# and `localize_bag` reads it from there). At the paper's resolution (5 cm, 1 degree) the grid's
# cube is 180 x 120 x 360 = 7,776,000 cells.
name: spl
size: [9.00, 6.00]            # extent in metres: x in [0, width], y in [0, height]
colours:                      # palette: name -> colour id (the pixel value, 1-255) and RGB for display
  pink:   {id: 1, rgb: [255, 105, 180]}
  yellow: {id: 2, rgb: [255, 215, 0]}
  cyan:   {id: 3, rgb: [0, 200, 220]}
  orange: {id: 4, rgb: [255, 140, 0]}
  green:  {id: 5, rgb: [40, 170, 60]}
  blue:   {id: 6, rgb: [40, 90, 230]}
lines:                        # white lines (display only; localization uses the beacons)
  - {type: segment, from: [0.000, 0.000], to: [9.000, 0.000]}
  - {type: segment, from: [9.000, 0.000], to: [9.000, 6.000]}
  - {type: segment, from: [9.000, 6.000], to: [0.000, 6.000]}
  - {type: segment, from: [0.000, 6.000], to: [0.000, 0.000]}
  - {type: segment, from: [4.500, 0.000], to: [4.500, 6.000]}
  - {type: segment, from: [0.000, 1.000], to: [1.650, 1.000]}
  - {type: segment, from: [1.650, 1.000], to: [1.650, 5.000]}
  - {type: segment, from: [1.650, 5.000], to: [0.000, 5.000]}
  - {type: segment, from: [0.000, 1.900], to: [0.600, 1.900]}
  - {type: segment, from: [0.600, 1.900], to: [0.600, 4.100]}
  - {type: segment, from: [0.600, 4.100], to: [0.000, 4.100]}
  - {type: segment, from: [9.000, 1.000], to: [7.350, 1.000]}
  - {type: segment, from: [7.350, 1.000], to: [7.350, 5.000]}
  - {type: segment, from: [7.350, 5.000], to: [9.000, 5.000]}
  - {type: segment, from: [9.000, 1.900], to: [8.400, 1.900]}
  - {type: segment, from: [8.400, 1.900], to: [8.400, 4.100]}
  - {type: segment, from: [8.400, 4.100], to: [9.000, 4.100]}
  - {type: circle, centre: [4.500, 3.000], radius: 0.750}
beacons:                      # id, position [x, y] in metres, colour from the palette
  - {id: 1, position: [0.000, 0.000], colour: pink}   # B0
  - {id: 2, position: [1.500, 0.000], colour: orange}   # B1
  - {id: 3, position: [3.000, 0.000], colour: green}   # B2
  - {id: 4, position: [4.500, 0.000], colour: yellow}   # B3
  - {id: 5, position: [6.000, 0.000], colour: pink}   # B4
  - {id: 6, position: [7.500, 0.000], colour: yellow}   # B5
  - {id: 7, position: [9.000, 0.000], colour: green}   # B6
  - {id: 8, position: [9.000, 1.500], colour: pink}   # R1
  - {id: 9, position: [9.000, 3.000], colour: cyan}   # R2
  - {id: 10, position: [9.000, 4.500], colour: yellow}   # R3
  - {id: 11, position: [9.000, 6.000], colour: cyan}   # T6
  - {id: 12, position: [7.500, 6.000], colour: orange}   # T5
  - {id: 13, position: [6.000, 6.000], colour: yellow}   # T4
  - {id: 14, position: [4.500, 6.000], colour: orange}   # T3
  - {id: 15, position: [3.000, 6.000], colour: blue}   # T2
  - {id: 16, position: [1.500, 6.000], colour: pink}   # T1
  - {id: 17, position: [0.000, 6.000], colour: blue}   # T0
  - {id: 18, position: [0.000, 4.500], colour: green}   # L3
  - {id: 19, position: [0.000, 3.000], colour: blue}   # L2
  - {id: 20, position: [0.000, 1.500], colour: cyan}   # L1

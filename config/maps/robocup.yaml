# The paper's RoboCup field (2.90 m x 2.40 m) with 12 beacons on its border.
# Six colours, each used twice, arranged so that no symmetry of the field
# (left-right mirror, bottom-up mirror, half turn) maps the colouring onto itself.
name: robocup
size: [2.90, 2.40]            # extent in metres: x in [0, width], y in [0, height]
colours:                      # palette: name -> colour id (the pixel value, 1-255) and RGB for display
  pink:   {id: 1, rgb: [255, 105, 180]}
  yellow: {id: 2, rgb: [255, 215, 0]}
  cyan:   {id: 3, rgb: [0, 200, 220]}
  orange: {id: 4, rgb: [255, 140, 0]}
  green:  {id: 5, rgb: [40, 170, 60]}
  blue:   {id: 6, rgb: [40, 90, 230]}
lines:                        # white lines (display only; localization uses the beacons)
  - {type: segment, from: [0.000, 0.000], to: [2.900, 0.000]}
  - {type: segment, from: [2.900, 0.000], to: [2.900, 2.400]}
  - {type: segment, from: [2.900, 2.400], to: [0.000, 2.400]}
  - {type: segment, from: [0.000, 2.400], to: [0.000, 0.000]}
  - {type: segment, from: [1.450, 0.000], to: [1.450, 2.400]}
  - {type: segment, from: [0.000, 0.700], to: [0.450, 0.700]}
  - {type: segment, from: [0.450, 0.700], to: [0.450, 1.700]}
  - {type: segment, from: [0.450, 1.700], to: [0.000, 1.700]}
  - {type: segment, from: [2.900, 0.700], to: [2.450, 0.700]}
  - {type: segment, from: [2.450, 0.700], to: [2.450, 1.700]}
  - {type: segment, from: [2.450, 1.700], to: [2.900, 1.700]}
  - {type: circle, centre: [1.450, 1.200], radius: 0.180}
beacons:                      # id, position [x, y] in metres, colour from the palette
  - {id: 1, position: [0.000, 0.000], colour: pink}   # B0
  - {id: 2, position: [0.725, 0.000], colour: yellow}   # B1
  - {id: 3, position: [1.450, 0.000], colour: cyan}   # B2
  - {id: 4, position: [2.175, 0.000], colour: orange}   # B3
  - {id: 5, position: [2.900, 0.000], colour: green}   # B4
  - {id: 6, position: [2.900, 1.200], colour: blue}   # R
  - {id: 7, position: [2.900, 2.400], colour: cyan}   # T4
  - {id: 8, position: [2.175, 2.400], colour: yellow}   # T3
  - {id: 9, position: [1.450, 2.400], colour: blue}   # T2
  - {id: 10, position: [0.725, 2.400], colour: pink}   # T1
  - {id: 11, position: [0.000, 2.400], colour: orange}   # T0
  - {id: 12, position: [0.000, 1.200], colour: green}   # L

# A field twice the RoboCup one in each direction, 5.80 m x 4.80 m (paper: scaling
# experiment), with the robocup.yaml beacon layout and colouring scaled up.
name: large
size: [5.80, 4.80]            # extent in metres: x in [0, width], y in [0, height]
colours:                      # palette: name -> colour id (the pixel value, 1-255) and RGB for display
  pink:   {id: 1, rgb: [255, 105, 180]}
  yellow: {id: 2, rgb: [255, 215, 0]}
  cyan:   {id: 3, rgb: [0, 200, 220]}
  orange: {id: 4, rgb: [255, 140, 0]}
  green:  {id: 5, rgb: [40, 170, 60]}
  blue:   {id: 6, rgb: [40, 90, 230]}
lines:                        # white lines (display only; localization uses the beacons)
  - {type: segment, from: [0.000, 0.000], to: [5.800, 0.000]}
  - {type: segment, from: [5.800, 0.000], to: [5.800, 4.800]}
  - {type: segment, from: [5.800, 4.800], to: [0.000, 4.800]}
  - {type: segment, from: [0.000, 4.800], to: [0.000, 0.000]}
  - {type: segment, from: [2.900, 0.000], to: [2.900, 4.800]}
  - {type: segment, from: [0.000, 1.400], to: [0.900, 1.400]}
  - {type: segment, from: [0.900, 1.400], to: [0.900, 3.400]}
  - {type: segment, from: [0.900, 3.400], to: [0.000, 3.400]}
  - {type: segment, from: [5.800, 1.400], to: [4.900, 1.400]}
  - {type: segment, from: [4.900, 1.400], to: [4.900, 3.400]}
  - {type: segment, from: [4.900, 3.400], to: [5.800, 3.400]}
  - {type: circle, centre: [2.900, 2.400], radius: 0.360}
beacons:                      # id, position [x, y] in metres, colour from the palette
  - {id: 1, position: [0.000, 0.000], colour: pink}   # B0
  - {id: 2, position: [1.450, 0.000], colour: yellow}   # B1
  - {id: 3, position: [2.900, 0.000], colour: cyan}   # B2
  - {id: 4, position: [4.350, 0.000], colour: orange}   # B3
  - {id: 5, position: [5.800, 0.000], colour: green}   # B4
  - {id: 6, position: [5.800, 2.400], colour: blue}   # R
  - {id: 7, position: [5.800, 4.800], colour: cyan}   # T4
  - {id: 8, position: [4.350, 4.800], colour: yellow}   # T3
  - {id: 9, position: [2.900, 4.800], colour: blue}   # T2
  - {id: 10, position: [1.450, 4.800], colour: pink}   # T1
  - {id: 11, position: [0.000, 4.800], colour: orange}   # T0
  - {id: 12, position: [0.000, 2.400], colour: green}   # L

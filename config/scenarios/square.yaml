# A lap of a 1.6 m x 1.2 m rectangle on the robocup field, counter-clockwise.
# start: the true start pose (metres, degrees); commands: one per step after step 0,
# each "drive forward metres, then turn degrees" (missing keys are 0).
start: {x: 0.65, y: 0.60, theta_deg: 0}
commands:
  - {forward: 0.40}
  - {forward: 0.40}
  - {forward: 0.40}
  - {forward: 0.40, turn_deg: 90}
  - {forward: 0.40}
  - {forward: 0.40}
  - {forward: 0.40, turn_deg: 90}
  - {forward: 0.40}
  - {forward: 0.40}
  - {forward: 0.40}
  - {forward: 0.40, turn_deg: 90}
  - {forward: 0.40}
  - {forward: 0.40}
  - {forward: 0.40, turn_deg: 90}

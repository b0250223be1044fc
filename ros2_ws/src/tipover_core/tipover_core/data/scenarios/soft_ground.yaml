name: soft_ground
description: >
  The paper's pick-and-place on soft ground: suspension stiffness halved (k = 1.75e6 N/m at
  both edges), same valve sequence. The base rocks much further forward before the
  retraction brings it back.
initial_pose: {boom: 0.9, stick: -2.2}
duration_s: 24.0
payload_kg: 5000.0
machine:
  suspension: {k_rear: 1.75e6, k_front: 1.75e6}
valves:
  - [0.0, 0.0, 0.0]
  - [5.0, 0.0, 0.0]
  - [5.2, -0.4, 1.0]
  - [10.0, -0.4, 1.0]
  - [10.2, 0.0, 0.0]
  - [13.8, 0.0, 0.0]
  - [14.0, 0.0, -1.0]
  - [16.8, 0.0, -1.0]
  - [17.0, 0.0, 0.0]
  - [24.0, 0.0, 0.0]

name: heavy_payload
description: >
  The safe pick-and-place with a log heavier than the machine can place there: 7,000 kg
  instead of 5,000 kg. The same moderate extension now lifts the rear edge.
initial_pose: {boom: 0.9, stick: -2.2}
duration_s: 20.0
payload_kg: 7000.0
valves:
  - [0.0, 0.0, 0.0]
  - [5.0, 0.0, 0.0]
  - [5.2, -0.15, 0.8]
  - [8.0, -0.15, 0.8]
  - [8.2, 0.0, 0.0]
  - [11.0, 0.0, 0.0]
  - [11.2, 0.15, -0.8]
  - [13.8, 0.15, -0.8]
  - [14.0, 0.0, 0.0]
  - [20.0, 0.0, 0.0]

name: safe_pick_and_place
description: >
  A pick-and-place within the machine's capacity: the same 5,000 kg log moved to a nearer dump
  position (boom down at 10 %, stick out at 50 % for 2.5 s), held, and brought back. Both
  edges keep their load throughout and the static moment margin stays above 30 % (the 25 %
  of a rated load plus room for a heavier payload hypothesis); the predictor should stay at
  OK.
initial_pose: {boom: 0.9, stick: -2.2}
duration_s: 20.0
payload_kg: 5000.0
valves:
  - [0.0, 0.0, 0.0]
  - [5.0, 0.0, 0.0]
  - [5.2, -0.1, 0.5]
  - [7.7, -0.1, 0.5]
  - [7.9, 0.0, 0.0]
  - [11.0, 0.0, 0.0]
  - [11.2, 0.1, -0.5]
  - [13.0, 0.1, -0.5]
  - [13.2, 0.0, 0.0]
  - [20.0, 0.0, 0.0]

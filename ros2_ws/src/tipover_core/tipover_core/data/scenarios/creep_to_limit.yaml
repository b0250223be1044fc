name: creep_to_limit
description: >
  A slow creep over the quasi-static limit: a 6,000 kg log moved out slowly (boom down at
  10 %, stick out at 25 %) from t = 5 s and never stopped. The mass centre passes the front
  edge in mid-stroke, the rear edge lifts with almost no dynamics, and the machine falls
  over the front edge as the creep goes on.
initial_pose: {boom: 0.9, stick: -2.2}
duration_s: 24.0
payload_kg: 6000.0
valves:
  - [0.0, 0.0, 0.0]
  - [5.0, 0.0, 0.0]
  - [5.5, -0.1, 0.25]
  - [24.0, -0.1, 0.25]

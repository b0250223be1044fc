name: pick_and_place
description: >
  The paper's task (Abo-Shanab & Sepehri, Section 4) with the 5,000 kg log: the base settles
  from rest with the grapple close to the base; at t = 5 s the implement extends towards a far
  dump position (boom down at 40 %, stick out at full spool for 5 s); the machine tips forward
  over the front edge B; when the base has rotated 8 degrees (t = 13.8 s in this model) the
  stick is folded in at full spool and the machine rolls back onto both edges. Lowering or
  raising the boom during the retraction is worse: raising lifts the load against the tipping
  moment. The grapple sweeps about 0.3 m below track level (the model has no implement-ground
  contact, as when loading from a ditch).
initial_pose: {boom: 0.9, stick: -2.2}   # q4, q5 [rad]
duration_s: 24.0
payload_kg: 5000.0
valves:          # [t (s), boom spool (1), stick spool (1)], linear between rows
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
# The same task as joint motion: [t (s), q4 (rad), q5 (rad)], minimum jerk between rows, at rest
# at each. Its extension peaks faster than the flow-limited valves, so the base reaches 8
# degrees earlier (t = 12.65 s), where the retraction starts.
prescribed:
  - [0.0, 0.9, -2.2]
  - [5.0, 0.9, -2.2]
  - [10.2, 0.056, -0.567]
  - [12.65, 0.056, -0.567]
  - [15.15, 0.057, -2.573]
  - [24.0, 0.057, -2.573]

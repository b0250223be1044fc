name: braking_stop
description: >
  A fast extension with a sudden stop: boom down at 50 % and stick out at full spool for
  4.5 s, then both spools slammed to neutral in 50 ms. The load's deceleration rocks the
  machine over the front edge (a braking-induced lift-off) although the final pose is
  statically stable.
initial_pose: {boom: 0.9, stick: -2.2}
duration_s: 16.0
payload_kg: 5000.0
valves:
  - [0.0, 0.0, 0.0]
  - [5.0, 0.0, 0.0]
  - [5.1, -0.5, 1.0]
  - [9.5, -0.5, 1.0]
  - [9.55, 0.0, 0.0]
  - [16.0, 0.0, 0.0]

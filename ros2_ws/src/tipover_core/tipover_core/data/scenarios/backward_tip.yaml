name: backward_tip
description: >
  Tipping backward over the rear edge: an empty grapple on a machine with a heavy
  counterweight (base mass centre 4.7 m behind the boom pivot, 0.7 m behind the rear edge),
  the arm raised and folded at full spool from a low, extended pose into the end stops. The
  front edge lifts as the arm stops at the top.
initial_pose: {boom: -0.3, stick: -0.4}
duration_s: 12.0
payload_kg: 0.0
machine:
  bodies:
    base: {mass: 12000.0, inertia: 90523.0, com: [-4.7, -0.6]}
valves:
  - [0.0, 0.0, 0.0]
  - [2.0, 0.0, 0.0]
  - [2.2, 1.0, -1.0]
  - [9.0, 1.0, -1.0]
  - [9.2, 0.0, 0.0]
  - [12.0, 0.0, 0.0]

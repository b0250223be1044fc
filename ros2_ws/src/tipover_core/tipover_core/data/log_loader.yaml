# Caterpillar excavator-based log-loader of Abo-Shanab & Sepehri (Tables I and II).
# SI units unless the key says otherwise. Frames: docs/conventions.md.
#
# Reading of the tables: Table II gives the base's mass centre in frame {x3 y3 z3}, the frame
# after Table I's *second* link-3 row (d3 = 1.5 m), i.e. at the boom pivot with x forward and
# y up. Boom and stick mass centres are in their tip frames {x4..}, {x5..} (x along the link).

machine: cat_log_loader

kinematics:            # Table I
  rear_offset: 4.0     # a3 in phase 1 = a_r [m]: rear edge A to the boom pivot, along the base
  front_offset: 1.0    # a_f [m]: boom pivot to the front edge B (a3 = -a_f in phase 2)
  pivot_height: 1.5    # d3 [m]: boom pivot above the edge line A-B
  boom_length: 5.2     # a4 [m]
  stick_length: 1.8    # a5 [m]

bodies:                # Table II; inertia = centroidal moment about z [kg m^2]
  base:  {mass: 12000.0, inertia: 90523.0, com: [-2.0, -0.6]}   # in {x3 y3} at the boom pivot
  boom:  {mass: 1830.0,  inertia: 15500.0, com: [-2.9, 0.2]}    # in {x4 y4} at the boom tip
  stick: {mass: 688.0,   inertia: 610.0,   com: [-0.9, 0.1]}    # in {x5 y5} at the stick tip

payload:
  mass: 5000.0         # [kg] point mass at the stick tip (the paper's log)

suspension:            # Kelvin-Voigt springs at the rear (1, edge A) and front (2, edge B) edges
  k_rear: 3.5e6        # k1 [N/m] (paper, Section 4)
  k_front: 3.5e6       # k2 [N/m]
  b_rear: 1.5e5        # B1 [N s/m]
  b_front: 1.5e5       # B2 [N s/m]
  # x0 [m]: natural length of the springs. Not given in the paper. 0.5 m is a tyre-and-
  # suspension sized choice; only the deflection x0 - y matters for forces, x0 sets the edge
  # height at which an edge leaves the ground.
  natural_length: 0.5

rigid_contact:
  restitution: 0.0     # coefficient of restitution of the base landing on an edge [1]

gravity: 9.81          # [m/s^2]

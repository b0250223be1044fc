# Hydraulic actuation of the log-loader's boom and stick (tipover_core.hydraulics).
# The paper leaves the hydraulics to its reference [1]; the values are those of a typical
# 20-tonne excavator, the class of machine the log-loader is built on. Units are in the key
# names; tipover_core.hydraulics converts to SI. Pressures are absolute.
#
# No-load joint speeds at full spool (tipover_core.hydraulics.function_speeds; they vary with
# the moment arm) [rad/s]:
#   q4 / q5        -0.9 / -2.6   -0.4 / -2.0   +0.1 / -1.4   +0.6 / -0.9   +1.1 / -0.35
#   boom up         0.61          0.35          0.33          0.39          0.60
#   boom down      -0.43         -0.25         -0.23         -0.28         -0.42
#   stick out       1.24          0.53          0.39          0.39          0.61
#   stick in       -1.79         -0.77         -0.57         -0.56         -0.88
# i.e. ~395 L/min into the cap side on boom-up and stick-in; full range in 5.1 s (boom up),
# 7.4 s (boom down, no load), 4.7 s (stick out), 3.2 s (stick in).
#
# Stiffness versus the fast integrator (RK4): on a one-joint rig (the boom or stick driving a
# rigid load with and without the 5-t payload, full-spool reversals into both end stops) RK4
# stays stable up to 5 ms; the worst local linearization over a grid of states (a chamber at
# its dead volume emptying near tank pressure) allows 1.65 ms. 1 ms has margin.
hydraulics:
  supply_pressure_bar: 280       # constant-pressure source (20-t excavators: 250-350 bar)
  tank_pressure_bar: 3           # return-line back-pressure (filter, cooler): 2-5 bar typical
  bulk_modulus_gpa: 1.2          # mineral oil, air-free, with hose compliance lumped in (1-1.5 GPa)
  density_kg_m3: 850             # ISO VG 46 mineral oil
  discharge_coefficient: 0.65    # sharp-edged spool orifice (0.6-0.7)
  # Laminar region of the orifice law. A physical transition (critical Reynolds number ~10) is
  # well below 1 bar; 3 bar keeps the stiffness of a fully open edge near dp = 0 (a stalled
  # cylinder) within RK4 at 1 ms. It changes the flow by < 0.6 % above 20 bar.
  laminar_transition_bar: 3
  # Entrained air: beta_eff = beta * (1 - exp(-(p - p_cav)/p_air)), an empirical fit of the usual
  # entrained-air curve: ~63 % of beta at 10 bar, > 99 % from 50 bar. It lets a cavitating
  # chamber decay towards p_cav instead of going negative.
  air_pressure_scale_bar: 10
  cavitation_pressure_bar: 0.1   # absolute pressure of air release / vapour: the pressure floor
  min_modulus_fraction: 0.001    # beta_eff never below 0.1 % of beta: a void refills, never sticks
  cavitation_relax_time_s: 0.002 # guard below p_cav; rate 500/s, well inside RK4 at 1 ms
  makeup_crack_bar: 0.5          # anti-cavitation check valves open 0.5 bar below tank pressure
  makeup_flow_lpm: 100           # make-up flow at makeup_override_bar below opening; a larger
  makeup_override_bar: 2         #   gain would make a low-pressure chamber too stiff for RK4
  holding_back_pressure_bar: 10  # unloaded chamber at rest (holding_pressures), typical

  boom:
    cylinders: 2                 # two cylinders in parallel under the boom (20-t excavator)
    bore_mm: 120                 # [mm] typical 20-t boom cylinder (issue 2)
    rod_mm: 85                   # [mm] likewise
    # Pins (see tipover_core.cylinder_geometry). Base pin in {x3 y3} from the boom pivot (on the
    # upper frame, just ahead of and below the pivot); rod pin on the boom's underside, along /
    # perpendicular to the boom from its pivot. Over q4 in joint_range_rad: L = 2.049..3.539 m,
    # moment arm dL/dq4 = +0.48 (ends) .. +0.88 m (near horizontal, where the load torque
    # peaks). Extension raises the boom (q4 up).
    base_pin_m: [0.10, -0.88]    # [m] chosen to maximise the smallest arm over the joint range
    rod_pin_m: [2.80, -0.45]     # [m] with a 1.2-1.5 m stroke (design search, see report)
    joint_range_rad: [-0.9, 1.1] # [rad] the product's boom range (issue 2)
    retracted_length_mm: 2030    # end stop ~20 mm beyond q4 = -0.9; dead length 0.5 m > 0 realistic
    stroke_mm: 1530              # 1.49 m needed by the joint range, plus ~20 mm to each end stop
    dead_volume_cap_l: 3.0       # [L] valve passages, ~3 m of DN25 pipe/hose, two cylinder ends
    dead_volume_rod_l: 3.0       # [L] likewise
    # Metering areas at full spool, sized so that the no-load flow at full spool is ~400 L/min
    # (the two ~200 L/min pumps of a 20-t excavator summed on boom-up): see function_speeds.
    # Equal edges: a plain critically lapped spool; boom-down is then slower than boom-up
    # without load and faster with it (gravity drives the cap side out through A->T).
    valve_area_pa_mm2: 42        # [mm^2] P->A
    valve_area_at_mm2: 42        # [mm^2] A->T
    valve_area_pb_mm2: 42        # [mm^2] P->B
    valve_area_bt_mm2: 42        # [mm^2] B->T
    spool_time_constant_s: 0.06  # pilot-operated main spool (0.05-0.08 s)
    spool_rate_limit_per_s: 10   # full stroke from centre in 0.1 s (null = no limit)
    leakage_lpm_per_100bar: 0.01 # spool clearance leakage per edge, ~10 cm^3/min at 100 bar
    viscous_friction_n_s_per_m: 4000   # per cylinder: 1.2 kN at 0.3 m/s
    coulomb_friction_n: 1500           # per cylinder: seals, ~0.5 % of the 320 kN stall force
    friction_velocity_m_s: 0.01        # tanh smoothing of the Coulomb term
    # End-of-stroke cushion (penalty spring-damper beyond the stroke ends), per cylinder:
    # 0.6 mm per 320 kN stall force; driving into a stop at full spool with the 5-t payload
    # penetrates 9 mm (boom) / 7 mm (stick) on the test rig. Damping ratio ~0.1 with the loaded
    # boom, ~0.6 with the empty stick; stiffer or more damped would push the empty stick's
    # eigenvalues towards RK4's limit at 1 ms.
    end_stiffness_n_per_m: 5.0e8
    end_damping_n_s_per_m: 4.0e6
    relief_pressure_bar: 320           # port (overload) relief, above the supply pressure
    relief_flow_lpm: 400               # relief characteristic: full pump flow ...
    relief_override_bar: 30            # ... at 30 bar above cracking (~10 % override)

  stick:
    cylinders: 1                 # one stick (arm) cylinder on top of the boom
    bore_mm: 140                 # [mm] typical 20-t stick cylinder (issue 2)
    rod_mm: 100                  # [mm] likewise
    # Base pin on top of the boom in {x4 y4} (the boom's tip frame: origin at the boom-stick
    # joint, x along the boom); rod pin on the stick's rear extension, in stick axes from the
    # boom-stick joint (negative x = behind the joint). Over q5 in joint_range_rad:
    # L = 2.032 (q5 = -0.35) .. 3.422 m (q5 = -2.6), dL/dq5 = -0.78 .. -0.24 m (smallest folded
    # in, where the stick hangs and its load torque is small). Extension folds the stick in
    # (q5 down); u_stick > 0 therefore retracts it.
    # The arm is largest where the stick is near horizontal and its load torque peaks, which the
    # weaker rod side (211 kN at 280 bar) must hold when the stick is opened out.
    base_pin_m: [-2.55, 0.85]    # [m] design search as for the boom, weighting q5 > -1.2 rad
    rod_pin_m: [-0.70, 0.35]     # [m] rear extension 0.78 m from the joint
    joint_range_rad: [-2.6, -0.35]  # [rad] the product's stick range (issue 2)
    retracted_length_mm: 2010    # end stop ~20 mm beyond q5 = -0.35
    stroke_mm: 1430              # 1.39 m needed, plus ~20 mm to each end stop
    dead_volume_cap_l: 3.0       # [L] ~5 m of pipe along the boom (DN25) plus hoses
    dead_volume_rod_l: 3.0       # [L] likewise
    valve_area_pa_mm2: 42        # [mm^2] ~400 L/min no-load at full spool (flow summation on
    valve_area_at_mm2: 42        #   stick-in), equal edges as for the boom
    valve_area_pb_mm2: 42        # [mm^2]
    valve_area_bt_mm2: 42        # [mm^2]
    spool_time_constant_s: 0.06  # [s] as the boom's spool
    spool_rate_limit_per_s: 10   # [1/s] as the boom's spool
    leakage_lpm_per_100bar: 0.01 # [L/min at 100 bar] as the boom's spool
    viscous_friction_n_s_per_m: 4000   # [N s/m] as a boom cylinder
    coulomb_friction_n: 1500           # [N] as a boom cylinder
    friction_velocity_m_s: 0.01        # [m/s]
    end_stiffness_n_per_m: 5.0e8       # [N/m] as a boom cylinder (see there)
    end_damping_n_s_per_m: 4.0e6       # [N s/m]
    relief_pressure_bar: 320           # [bar] port relief, as the boom's
    relief_flow_lpm: 400               # [L/min] ...
    relief_override_bar: 30            # [bar] ... at 30 bar override

# Stability of the machine against tipping over its rear edge A or its front edge B:
# measures of the current state and the predictor's look-ahead over `horizon`.
# Every margin is positive when stable and crosses zero where the machine starts to tip
# about that edge. Frames follow REP-103 (base_link x forward, y left, z up); pitch is
# positive NOSE DOWN (= -q3 of tipover_core). zmp_x is measured in the frame `ground`
# (docs/conventions.md): along the support line from the rear edge A towards the front edge B,
# origin at A; it is base_link's x axis shifted back to A, so it has no TF frame of its own.
# When level is LEVEL_STALE there is no valid prediction: the fields marked "NaN when STALE"
# hold NaN (not 0), branch is BRANCH_NONE; pitch is the last pitch received (NaN before the
# first) and payload_mass the payload in use.

# Alert level (same values as TipoverAlert)
uint8 LEVEL_OK=0       # no tip-over risk predicted within the horizon
uint8 LEVEL_CAUTION=1  # margin reduced, no lift-off predicted
uint8 LEVEL_WARNING=2  # lift-off of an edge predicted within the horizon
uint8 LEVEL_DANGER=3   # tip-over (point of no return) predicted within the horizon, or an edge lifted now
uint8 LEVEL_STALE=4    # inputs stale, missing or invalid: no valid prediction

# Prediction branch that produced the predicted worst case
uint8 BRANCH_NONE=0  # no prediction made (e.g. LEVEL_STALE)
uint8 BRANCH_HOLD=1  # the current valve commands held over the horizon
uint8 BRANCH_STOP=2  # all spools to neutral now

std_msgs/Header header  # stamp: time of the joint state this answers [ROS time]; frame_id: "base_link"
uint8 level             # alert level, one of LEVEL_*

# Current measures (from the estimated present state)
float64 moment_margin_front          # [N*m] static moment margin about the front edge B: restoring minus overturning moment of the weights about B; NaN when STALE
float64 moment_margin_rear           # [N*m] static moment margin about the rear edge A: restoring minus overturning moment of the weights about A; NaN when STALE
float64 moment_margin_front_fraction # [1] moment_margin_front as a fraction of the restoring moment about B (1 = nothing overturns, 0 = tipping); NaN when STALE
float64 moment_margin_rear_fraction  # [1] moment_margin_rear as a fraction of the restoring moment about A (1 = nothing overturns, 0 = tipping); NaN when STALE
float64 force_angle_front            # [N*m*rad] Force-Angle measure about the front edge B (Papadopoulos & Rey): beta = theta*|d|*|f|; NaN when STALE
float64 force_angle_rear             # [N*m*rad] Force-Angle measure about the rear edge A (Papadopoulos & Rey): beta = theta*|d|*|f|; NaN when STALE
float64 force_angle_min              # [N*m*rad] min(force_angle_front, force_angle_rear); NaN when STALE
float64 zmp_x                        # [m] zero-moment point along the support line, forward from the rear edge A (frame `ground`); NaN if undefined (nothing presses the machine onto the ground); NaN when STALE
float64 zmp_distance_front           # [m] distance from the ZMP back to the front edge B, positive inside the support; NaN when STALE
float64 zmp_distance_rear            # [m] distance from the rear edge A forward to the ZMP, positive inside the support; NaN when STALE
float64 energy_margin_front          # [J] energy stability margin about the front edge B: work needed to tip the machine over B; NaN when STALE
float64 energy_margin_rear           # [J] energy stability margin about the rear edge A: work needed to tip the machine over A; NaN when STALE
float64 rear_edge_force              # [N] upward ground reaction on the rear edge A (0 when lifted); NaN when STALE
float64 front_edge_force             # [N] upward ground reaction on the front edge B (0 when lifted); NaN when STALE
float64 rear_edge_lift               # [m] height of the rear edge A above its spring's natural length, 0 when in contact; NaN when STALE
float64 front_edge_lift              # [m] height of the front edge B above its spring's natural length, 0 when in contact; NaN when STALE
float64 pitch                        # [rad] base pitch about +y of base_link, REP-103: positive nose down

# Predicted measures (worst case over the horizon and both branches, nominal parameters; the
# *_spread fields say how far the parameter hypotheses move them)
float64 horizon                      # [s] prediction horizon
uint8 branch                         # branch that produced the worst case, one of BRANCH_*
float64 predicted_min_margin         # [1] minimum over horizon and branches of the moment-margin fraction (min of front and rear); NaN when STALE
float64 predicted_min_margin_spread  # [1] spread (max - min) of predicted_min_margin over the parameter hypotheses (e.g. payload); NaN when STALE
float64 predicted_peak_pitch         # [rad] largest predicted pitch magnitude with its sign, REP-103: positive nose down; NaN when STALE
float64 time_to_liftoff              # [s] time until an edge is predicted to lift off; +inf if none within the horizon, 0 if lifted now; NaN when STALE
float64 time_to_liftoff_spread       # [s] spread of time_to_liftoff over the parameter hypotheses (0 if a single hypothesis); NaN when STALE
float64 time_to_no_return            # [s] time until the total mass centre passes beyond the pivot edge (point of no return), earlier of the two branches with the nominal parameters; +inf if none within the horizon. TipoverAlert.time_to_tipover also takes the parameter hypotheses; NaN when STALE
float64 payload_mass                 # [kg] payload mass used in the prediction
float64 payload_mass_std             # [kg] standard deviation of the payload estimate, 0 if the payload is given; NaN when STALE
float64 cycle_time                   # [s] wall-clock compute time of this prediction cycle

# The inputs the node had when it ran this cycle (zero: none yet): the newest pitch sample and
# valve commands received, valid or not, and its first joint state (the payload estimate
# remembers every one since). `tipover evaluate --inputs recorded` hands the monitor exactly
# these, so an offline run reproduces the node's outputs bit for bit.
builtin_interfaces/Time input_pitch_stamp        # newest base-pitch sample (/base/imu or /base/state)
builtin_interfaces/Time input_boom_valve_stamp   # newest /valves/boom command
builtin_interfaces/Time input_stick_valve_stamp  # newest /valves/stick command
builtin_interfaces/Time input_first_joint_stamp  # first /joint_states the node took

# ROS parameters of the predictor node (tipover_predictor.predictor_node), with their defaults.
# Generated from tipover_core.monitor_params (python -m tipover_core.monitor_params yaml);
# tests/unit/test_monitor_params.py checks it. Every parameter is read once at start.
# Use with `--ros-args --params-file predictor.yaml` or from launch/tipover_launch.py;
# the key matches the node in any namespace (/**/).
/**/tipover_predictor:
  ros__parameters:
    machine_yaml: ""          # machine YAML path; empty: the bundled paper machine
    payload_kg: -1.0          # [kg] payload mass if known; negative or NaN: estimated online
    horizon_s: 3.0            # [s] prediction horizon: how far ahead each cycle rolls the machine forward
    rate_hz: 50.0             # [Hz] prediction cycle rate (the /tipover/margin rate)
    stale_s: 0.2              # [s] a joint state or base pitch older than this gives STALE
    deadman_s: 0.2            # [s] a valve command older than this counts as neutral
    rollout_max_step_s: 0.1   # [s] longest rollout integration step (adaptive, error-controlled below it)
    rollout_rtol: 1.0e-6      # [1] relative error tolerance of the rollout integration
    band_every: 3             # cycles between two rollouts of the parameter hypotheses
    payload_band: 0.05        # [1] half-width of the payload hypotheses around a given payload, relative
    suspension_band: 0.3      # [1] relative stiffness and damping drop of the soft-suspension hypothesis
    joint_names: [boom_joint, stick_joint] # names of the boom and stick joints in sensor_msgs/JointState
    pitch_source: imu         # base pitch from /base/imu (imu) or /base/state (base_state)
    sensor_reliability: best_effort # QoS of the joint-state and pitch subscriptions: best_effort matches every driver (REP-2003); reliable loses no sample to a busy reader, which a bit-for-bit replay needs
    alert_heartbeat_s: 1.0    # [s] /tipover/alert is republished at least this often
    min_subscribers: 0        # subscribers of /tipover/margin to wait for before taking inputs (tipover run --record: 2)
    wait_s: 10.0              # [s] then take inputs with one subscriber
    thresholds:
      caution_margin: 0.25    # [1] CAUTION when the predicted minimum static moment-margin fraction over the horizon is below this (danger_margin <= warning_margin <= caution_margin)
      warning_margin: 0.05    # [1] WARNING when the predicted minimum moment-margin fraction is below this
      danger_margin: 0.0      # [1] DANGER when the predicted minimum moment-margin fraction is below this
      danger_rotation: 0.0873 # [rad] DANGER when the base is predicted to pitch this far (0.0873 rad = 5 deg)
      warning_lift: 0.05      # [m] WARNING when an edge is predicted to rise this far above the springs' natural length
      release_s: 0.5          # [s] a lower level is reported only after its condition held this long
      margin_deadband: 0.03   # [1] the margin thresholds are raised by this while a level is being released

# ROS parameters of the predictor node (tipover_predictor.predictor_node), with their defaults.
# Every parameter is read once at start. Use with `--ros-args --params-file predictor.yaml`
# or from launch/tipover_launch.py. The key matches the node in any namespace (/**/). Alert levels: see tipover_core/alerts.py.
/**/tipover_predictor:
  ros__parameters:
    machine_yaml: ""          # machine YAML; "" = bundled paper machine
    payload_kg: -1.0          # [kg] payload if known; negative or .nan = estimated online
    horizon_s: 3.0            # [s] prediction horizon
    rate_hz: 50.0             # [Hz] prediction cycle rate (/tipover/margin rate)
    stale_s: 0.2              # [s] joint state or pitch older than this gives STALE
    deadman_s: 0.2            # [s] a valve command older than this counts as neutral
    rollout_max_step_s: 0.1   # [s] longest rollout step (adaptive, error-controlled below it)
    rollout_rtol: 1.0e-6      # [1] relative error tolerance of the rollout integration
    band_every: 3             # cycles between two rollouts of the parameter hypotheses
    payload_band: 0.05        # [1] half-width of the payload hypotheses around a given payload
    suspension_band: 0.3      # [1] relative stiffness and damping drop of the soft hypothesis
    pitch_source: imu         # imu (/base/imu) | base_state (/base/state)
    alert_heartbeat_s: 1.0    # [s] /tipover/alert is republished at least this often
    min_subscribers: 0        # subscribers of /tipover/margin before taking inputs (tipover run --record: 2)
    wait_s: 10.0              # [s] then take inputs with one
    thresholds:
      caution_margin: 0.25    # [1] CAUTION below this predicted min moment-margin fraction
      warning_margin: 0.05    # [1] WARNING below this fraction
      danger_margin: 0.0      # [1] DANGER below this fraction
      danger_rotation: 0.0873 # [rad] DANGER when the base is predicted to pitch this far
      warning_lift: 0.05      # [m] WARNING when an edge is predicted to lift this high
      release_s: 0.5          # [s] a lower level must hold this long before it is reported
      margin_deadband: 0.03   # [1] margin thresholds are raised by this while releasing

# ROS parameters of the simulator node (tipover_sim.simulator_node), with their defaults.
# Every parameter is read once at start. Use with `--ros-args --params-file simulator.yaml`
# or from launch/sim_launch.py. The keys match these nodes in any namespace (/**/).
/**/tipover_simulator:
  ros__parameters:
    machine_yaml: ""          # machine YAML (tipover_core.params format); "" = bundled paper machine
    scenario: ""              # scenario whose initial pose and payload to start from; "" = none
    initial_boom: 0.9         # [rad] q4 at start (default: the scenario's)
    initial_stick: -2.2       # [rad] q5 at start (default: the scenario's)
    contact: compliant        # compliant (the paper's springs) | rigid
    rate_hz: 100.0            # [Hz] publishing rate, in simulated time
    dt: 0.001                 # [s] internal integration step
    deadman_s: 0.2            # [s] a spool whose last valid command is older returns to neutral
    publish_clock: false      # publish /clock (run the other nodes with use_sim_time:=true)
    time_scale: 1.0           # simulated seconds per wall second; other than 1 needs publish_clock
    min_subscribers: 0        # subscribers of /joint_states and /base/imu before time starts (tipover run: 1, 2 with a recorder)
    wait_s: 10.0              # [s] then start with one
    # Overrides of the machine YAML (default: its values, or the scenario's payload):
    # payload_kg: 5000.0      # [kg] payload at the stick tip
    # k_rear: 3.5e6           # [N/m] rear-edge spring stiffness
    # k_front: 3.5e6          # [N/m] front-edge spring stiffness
    # b_rear: 1.5e5           # [N*s/m] rear-edge damping
    # b_front: 1.5e5          # [N*s/m] front-edge damping
    # natural_length: 0.5     # [m] spring natural length x0

/**/tipover_scenario_player:
  ros__parameters:
    scenario: pick_and_place  # bundled scenario name or path of a scenario YAML
    rate_hz: 50.0             # [Hz] command rate
    loop: false               # restart the script when it ends (else exit)
    min_subscribers: 1        # subscribers per valve topic before the script starts (tipover run: 2, 3 with a recorder)
    wait_s: 10.0              # [s] then start with one

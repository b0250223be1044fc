"""Simulator, predictor and scenario player (needs a full ROS 2 install).

``ros2 launch tipover_predictor tipover_launch.py [scenario:=safe_pick_and_place]``: the same
loop as ``tipover run``. The player holds the script until both valve topics have two
subscribers, the simulator and the predictor (which subscribes once its kernels are ready), so
no part of the task goes unwatched; the launch ends when the player finishes, as ``tipover
run`` does. Arguments: ``scenario`` (default pick_and_place), ``sim_params`` and
``predictor_params`` (default: the installed config files), ``time_scale`` (other than 1.0
runs every node on the simulator's /clock), ``namespace`` (of the nodes and their topics,
e.g. ``/loader2``, so that several machines share a domain; default: the root), ``loop``
(repeat the script until Ctrl-C; default false), ``keep_alive`` (keep simulator and
predictor running after the script ends; default false) and ``state_publisher`` (default
true: also robot_description, /tf and tipover/markers).
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.conditions import IfCondition, UnlessCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """The three nodes, sharing the scenario and the clock."""
    sim_share = Path(get_package_share_directory("tipover_msgs_sim"))
    share = Path(get_package_share_directory("tipover_predictor"))
    scenario = LaunchConfiguration("scenario")
    sim_params = LaunchConfiguration("sim_params")
    time_scale = LaunchConfiguration("time_scale")
    namespace = LaunchConfiguration("namespace")
    sim_time = PythonExpression(["float('", time_scale, "') != 1.0"])
    player = Node(
        package="tipover_msgs_sim",
        executable="scenario_player",
        name="tipover_scenario_player",
        namespace=namespace,
        parameters=[
            sim_params,
            {
                "scenario": scenario,
                "use_sim_time": sim_time,
                "loop": LaunchConfiguration("loop"),
                # the simulator and the predictor: the predictor subscribes once it is ready
                "min_subscribers": 2,
            },
        ],
        output="screen",
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario",
                default_value="pick_and_place",
                description="bundled scenario name or scenario YAML path",
            ),
            DeclareLaunchArgument(
                "sim_params",
                default_value=str(sim_share / "config/simulator.yaml"),
                description="ROS parameters of the simulator and player",
            ),
            DeclareLaunchArgument(
                "predictor_params",
                default_value=str(share / "config/predictor.yaml"),
                description="ROS parameters of the predictor",
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="namespace of the nodes and topics"
            ),
            DeclareLaunchArgument(
                "time_scale", default_value="1.0", description="simulated seconds per wall second"
            ),
            DeclareLaunchArgument(
                "state_publisher",
                default_value="true",
                description="also run the state publisher (robot_description, /tf, markers)",
            ),
            DeclareLaunchArgument(
                "loop", default_value="false", description="repeat the script until Ctrl-C"
            ),
            DeclareLaunchArgument(
                "keep_alive",
                default_value="false",
                description="keep simulator and predictor running after the script ends",
            ),
            Node(
                package="tipover_msgs_sim",
                executable="simulator_node",
                name="tipover_simulator",
                namespace=namespace,
                parameters=[
                    sim_params,
                    {"scenario": scenario, "publish_clock": sim_time, "time_scale": time_scale},
                ],
                output="screen",
            ),
            Node(
                package="tipover_predictor",
                executable="predictor_node",
                name="tipover_predictor",
                namespace=namespace,
                parameters=[LaunchConfiguration("predictor_params"), {"use_sim_time": sim_time}],
                output="screen",
            ),
            player,
            RegisterEventHandler(
                OnProcessExit(target_action=player, on_exit=[EmitEvent(event=Shutdown())]),
                condition=UnlessCondition(LaunchConfiguration("keep_alive")),
            ),
            Node(
                package="tipover_msgs_sim",
                executable="state_publisher",
                name="tipover_state_publisher",
                namespace=namespace,
                parameters=[{"scenario": scenario, "use_sim_time": sim_time}],
                output="screen",
                condition=IfCondition(LaunchConfiguration("state_publisher")),
            ),
        ]
    )

"""Simulator, predictor and scenario player (needs a full ROS 2 install).

``ros2 launch tipover_predictor tipover_launch.py [scenario:=safe_pick_and_place]``: the same
loop as ``tipover run``. Arguments: ``scenario`` (default pick_and_place), ``sim_params`` and
``predictor_params`` (default: the installed config files), ``time_scale`` (other than 1.0
runs every node on the simulator's /clock), ``namespace`` (of the nodes and their topics,
e.g. ``/loader2``, so that several machines share a domain; default: the root),
``state_publisher`` (default true: also robot_description, /tf and tipover/markers).
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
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
            Node(
                package="tipover_msgs_sim",
                executable="scenario_player",
                name="tipover_scenario_player",
                namespace=namespace,
                parameters=[sim_params, {"scenario": scenario, "use_sim_time": sim_time}],
                output="screen",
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

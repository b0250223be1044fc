"""The simulator node alone: ``ros2 launch tipover_msgs_sim sim_launch.py`` (full ROS 2 install).

Arguments: ``params_file`` (default: the installed config/simulator.yaml), ``scenario`` (initial
pose and payload from a scenario; default none), ``play`` (also run the scenario player on that
scenario, or pick_and_place if none is given), ``namespace`` (of the nodes and their topics,
e.g. ``/loader2``; default: the root), ``state_publisher`` (default true: also
robot_description, /tf and tipover/markers).
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """Simulator (and optionally the scenario player) with the installed parameters."""
    share = Path(get_package_share_directory("tipover_msgs_sim"))
    params_file = LaunchConfiguration("params_file")
    scenario = LaunchConfiguration("scenario")
    played = PythonExpression(["'", scenario, "' or 'pick_and_place'"])
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "params_file",
                default_value=str(share / "config/simulator.yaml"),
                description="ROS parameters of the simulator and player",
            ),
            DeclareLaunchArgument(
                "scenario",
                default_value="",
                description="scenario for the initial pose and payload",
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="namespace of the nodes and topics"
            ),
            DeclareLaunchArgument(
                "play", default_value="false", description="also play the scenario's valve script"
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
                namespace=LaunchConfiguration("namespace"),
                parameters=[params_file, {"scenario": scenario}],
                output="screen",
            ),
            Node(
                package="tipover_msgs_sim",
                executable="scenario_player",
                name="tipover_scenario_player",
                namespace=LaunchConfiguration("namespace"),
                parameters=[params_file, {"scenario": played}],
                output="screen",
                condition=IfCondition(LaunchConfiguration("play")),
            ),
            Node(
                package="tipover_msgs_sim",
                executable="state_publisher",
                name="tipover_state_publisher",
                namespace=LaunchConfiguration("namespace"),
                parameters=[{"scenario": scenario}],
                output="screen",
                condition=IfCondition(LaunchConfiguration("state_publisher")),
            ),
        ]
    )

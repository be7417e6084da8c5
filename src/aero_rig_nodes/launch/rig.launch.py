"""Desktop-ROS bring-up of the quarter-car rig (`ros2 launch aero_rig_nodes rig.launch.py`).

The same graph as `ros2 run aero_rig_nodes bringup` (which this workspace uses,
because `launch` is not installable from PyPI): logger, aero loader, plant, post,
one process each, all with the paper's params file. Arguments: params_file, bag,
aero (true/false). Untested here for that reason; kept small so it stays obvious.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    params = LaunchConfiguration("params_file")
    aero = LaunchConfiguration("aero")
    default_params = PathJoinSubstitution([FindPackageShare("aero_rig_nodes"), "config", "quarter_car_paper.yaml"])
    waits_with_logger = ["quarter_car_plant", "bag_logger"]
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params),
        DeclareLaunchArgument("bag", default_value="bags/rig_launch"),
        DeclareLaunchArgument("aero", default_value="true"),
        Node(package="aero_rig_nodes", executable="bag_logger", name="bag_logger",
             parameters=[{"output_dir": LaunchConfiguration("bag")}]),
        Node(package="aero_rig_nodes", executable="aero_load", name="aero_load", condition=IfCondition(aero),
             parameters=[params, {"wait_for_nodes": waits_with_logger}]),
        Node(package="aero_rig_nodes", executable="quarter_car_plant", name="quarter_car_plant",
             condition=IfCondition(aero),
             parameters=[params, {"aero_enabled": True, "wait_for_nodes": ["aero_load", "bag_logger"]}]),
        Node(package="aero_rig_nodes", executable="quarter_car_plant", name="quarter_car_plant",
             condition=UnlessCondition(aero),
             parameters=[params, {"aero_enabled": False, "wait_for_nodes": ["bag_logger"]}]),
        Node(package="aero_rig_nodes", executable="road_post", name="road_post",
             parameters=[params, {"wait_for_nodes": waits_with_logger}]),
    ])

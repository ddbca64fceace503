"""Planner and simulated vehicle, for users with a full ROS 2 install.

    ros2 launch swingfree_ros sim_flight.launch.py
    ros2 run swingfree_ros mission --waypoints \
        $(ros2 pkg prefix swingfree_ros)/share/swingfree_ros/params/mission_9.yaml

On hardware, start only the planner (with your mocap topics remapped) next to the autopilot
bridge; see the README.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node


def generate_launch_description():
    params = os.path.join(get_package_share_directory('swingfree_ros'), 'params')
    return LaunchDescription([
        Node(package='swingfree_ros', executable='sim_vehicle', output='screen',
             parameters=[os.path.join(params, 'sim_vehicle.yaml')]),
        Node(package='swingfree_ros', executable='planner_node', output='screen',
             parameters=[os.path.join(params, 'planner.yaml')]),
    ])

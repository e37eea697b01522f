"""quad_gait_planner: ZMP-based gait planning for a 12-joint quadruped (Solo-12).

The algorithm core (robot model, Bezier swing curves, ZMP, optimisation) is
ROS-free; only the ``*_node.py`` modules and ``ros_conversions.py`` touch rclpy
and the ``*_msgs`` packages.
"""

__version__ = "0.1.0"

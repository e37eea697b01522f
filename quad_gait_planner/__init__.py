"""quad_gait_planner: ZMP-certified crawl-gait planning for 12-joint point-foot quadrupeds.

Subpackages, from the robot up:

- ``model``: robot files, the pinocchio robot model, DH kinematics, leg IK, dynamics.
- ``gait``: Bezier curves, the crawl gait, whole-body motion, support polygons, the ZMP,
  the joint trajectory's points.
- ``planning``: the symbolic model, C code generation, batch evaluation, the NLP and its
  constraint families, warm starts, the planner, plan I/O.
- ``sim``: the plant (contacts, targets, events, the integrator) and trajectory execution.
- ``evaluation``: the paper's analyses, robustness trials, replay of other solvers' answers.
- ``viz``: the browser view's scene.
- ``ros``: everything that touches rclpy or messages (conversions, parameters, recording,
  node processes, the demo, and ``ros.nodes``); nothing outside it imports ROS.
"""

__version__ = "0.1.0"

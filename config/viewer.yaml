# Parameters of the viewer node at their defaults (ros2 run quad_gait_planner viewer
# --ros-args --params-file FILE).  Rendered from PARAMETERS in
# quad_gait_planner/ros/nodes/viewer.py by
# `scripts/with_env.sh python -m quad_gait_planner.ros.parameter_files --write`.
viewer:
  ros__parameters:
    # a shipped robot's name (a1, anymal, anymal_c, b1, default, go1, go2, hyq, laikago,
    # solo12) or a robot file path; must be the plant's
    robot: default
    # address the web server listens on ('0.0.0.0': every interface)
    host: 127.0.0.1
    # web server port (taken: the next free one; 0: any free port); range 0 .. 65535
    port: 8080
    # scene updates sent to the browsers per second (wall clock) [Hz]; range 1 .. 120
    update_rate: 30.0
    # route resends per second at most (each carries the whole route) [Hz]; range 0.1 .. 120
    route_rate: 5.0
    # points kept per route (planned and measured ZMP, body path); range 10 .. 1e+06
    trail_length: 5000
    # a route point closer than this to the previous one is not kept [m]; range 0 .. 0.1
    trail_spacing: 0.002

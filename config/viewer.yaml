# Parameters of the viewer node (ros2 run quad_gait_planner viewer --ros-args --params-file ...).
# Units: seconds, hertz, metres; see PARAMETERS in quad_gait_planner/viewer_node.py for bounds.
viewer:
  ros__parameters:
    robot: default          # "default", "solo12" or a DH robot .yaml file: must be the plant's
    host: 127.0.0.1         # web server address; 0.0.0.0 to be reachable from other machines
    port: 8080              # web server port: open http://<host>:<port>/ (taken: the next free one; 0: any)
    update_rate: 30.0       # scene updates sent to the browsers per second, wall clock [Hz] (1 .. 120)
    route_rate: 5.0         # route resends per second, at most: each carries the whole route [Hz] (0.1 .. 120)
    trail_length: 5000      # points kept per route: planned and measured ZMP, body path (10 .. 1e6)
    trail_spacing: 0.002    # a route point closer than this to the previous one is dropped [m] (0 .. 0.1)

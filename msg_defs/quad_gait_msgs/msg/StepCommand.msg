# A request to plan one crawl-gait cycle (four leg steps).
# All quantities in SI units.

std_msgs/Header header    # stamp: time of the request; frame_id: frame the command refers to (e.g. "base_link")
float64 length            # stride: how far each foot, and the body, advance per gait cycle, forward in the body frame [m] (> 0; with lateral or turn any sign, 0 included)
float64 height            # swing apex: the swing foot's height above the ground [m]
float64 speed             # the feet's mean travel per cycle over its duration (straight: the body's mean speed); one step lasts travel / (4 speed) [m/s]
float64 lateral           # sideways stride per gait cycle, left positive, body frame [m] (default 0)
float64 turn              # yaw change per gait cycle, counter-clockwise positive [rad] (default 0)

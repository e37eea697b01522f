# A request to plan one gait cycle of a walking gait.
# All quantities in SI units.

std_msgs/Header header    # stamp: time of the request; frame_id: frame the command refers to (e.g. "base_link")
float64 length            # stride length: forward foot displacement per step [m]
float64 height            # swing apex: maximum foot clearance above the ground during swing [m]
float64 speed             # mean forward speed of the base over the cycle [m/s]

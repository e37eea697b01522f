# A request to plan one crawl-gait cycle (four leg steps).
# All quantities in SI units.

std_msgs/Header header    # stamp: time of the request; frame_id: frame the command refers to (e.g. "base_link")
float64 length            # stride: how far each foot, and the body, advance per gait cycle [m]
float64 height            # swing apex: the swing foot's height above the ground [m]
float64 speed             # mean forward body speed; one step lasts length / (4 speed) [m/s]

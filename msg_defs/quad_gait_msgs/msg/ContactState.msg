# What the plant's feet feel at one instant.  SI units, world frame (REP 103).

std_msgs/Header header            # stamp: simulated time; frame_id: the world frame
string[] leg_names                # ["lf", "rf", "lh", "rh"]
bool[] in_contact                 # per leg: the foot is a contact (physics, not the plan)
geometry_msgs/Vector3[] forces    # per leg: ground reaction force on the foot [N]
bool centre_of_pressure_valid     # false when no foot carries a vertical load
geometry_msgs/Point centre_of_pressure  # the measured ZMP: CoP of the contact forces on the ground [m]
float64 support_margin            # CoP distance inside the contact feet's polygon [m] (negative: outside)

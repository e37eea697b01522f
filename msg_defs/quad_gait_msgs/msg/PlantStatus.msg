# The plant's account of what really happened.  SI units.
# Sent when something happens (an event), and exactly once per trajectory as its terminal answer:
# "done" (the summary of an executed one), "rejected" (refused before it ran, the field named) or
# "aborted" (ended by a failure while it ran).

std_msgs/Header header               # stamp: simulated time
string state                         # "executing", "done" (summary), "fell", "rejected", "aborted", "idle"
string reason                        # why: the event, or the rejected field and the problem
builtin_interfaces/Time trajectory_stamp  # header.stamp of the trajectory this is about
string[] events                      # "kind leg t=...: detail" for tip, slip, fall, liftoff, touchdown
int32 tips                           # feet that left the ground while the plan had them in stance
int32 slips                          # contacts whose tangential force exceeded mu * normal force
int32 falls                          # 1 when the base height or tilt passed its limit
float64 min_cop_margin               # smallest CoP margin inside the contact polygon, >= 3 contacts [m]
float64 distance                     # base x travelled during the trajectory [m]
float64 max_torque                   # largest |joint torque| applied [N m]
float64 max_load_error               # largest |measured - planned| normal force of a foot, as a share of the robot's weight (NaN: its gait_plan had no planned forces) [-]
float64 duration                     # simulated time of the trajectory [s]
float64 real_time_factor             # simulated seconds per wall-clock second

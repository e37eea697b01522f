# The result of planning one gait cycle for a StepCommand.
# All quantities in SI units. The arrays time, base_poses, planned_zmp_x,
# planned_zmp_y and contact_mask have one entry per time sample (same length).

std_msgs/Header header        # stamp: time the plan was produced; frame_id: world/odom frame of poses and ZMP
StepCommand command           # the command this plan answers (echoed)
builtin_interfaces/Time execution_start  # the header.stamp of this plan's JointTrajectory (zero when none)

# Outcome
bool success                  # true when the planner produced a feasible plan
string reason                 # human-readable reason on failure (empty on success)

# Gait parameters
string sequence               # leg swing sequence of the paper's fig. 7: "A", "B" or "C"
float64 per                   # fraction of the step time T in which the body moves with all four feet on the ground [-], 0..1
float64 yh                    # lateral body offset from the feet's mid-line while a leg swings [m]
float64 step_duration         # step time T: duration of one step, all three phases [s]
float64 min_zmp_margin        # smallest distance of the planned ZMP inside the support polygon, re-checked at 1 kHz [m]

# Solver statistics
float64 solve_time            # wall-clock time of the optimisation [s]
int32 iterations              # number of solver iterations [-]
string solver_status          # solver return status (e.g. "Solve_Succeeded")

# Time series (one entry per sample)
float64[] time                # sample times from the start of execution (the trajectory's header.stamp) [s]
geometry_msgs/Pose[] base_poses   # base pose per sample: position [m], orientation as unit quaternion [-]
float64[] planned_zmp_x       # planned ZMP x per sample [m]
float64[] planned_zmp_y       # planned ZMP y per sample [m]
geometry_msgs/Point[] foot_positions  # 4 per sample (sample-major, legs in leg_names order), world frame [m]
uint8[] contact_mask          # one byte per sample: bit i set when leg i of leg_names (lf=0, rf=1, lh=2, rh=3) is in stance [-]
string[] leg_names            # leg order for contact_mask bits: ["lf", "rf", "lh", "rh"]

# The result of planning one gait cycle for a StepCommand.
# All quantities in SI units. The arrays time, planned_zmp_x, planned_zmp_y and
# contact_mask have one entry per time sample (same length); base_positions 3,
# base_orientations 4 and foot_positions 12 per sample, sample-major. Flat float64
# arrays rather than Pose[] and Point[]: a subscriber takes each as one block
# (0.2 ms instead of 4.9 ms in rclpy for a 4 s cycle's 401 samples).

std_msgs/Header header        # stamp: time the plan was produced; frame_id: world/odom frame of poses and ZMP
StepCommand command           # the command this plan answers (echoed)
builtin_interfaces/Time execution_start  # the header.stamp of this plan's JointTrajectory (zero when none)

# Outcome
bool success                  # true when the planner produced a feasible plan
string reason                 # "ok" on success, else the human-readable reason it failed
string start_state            # where the cycle starts: "nominal" (the standing pattern), "chained" (the previous plan's end), "measured" (the robot's measured state)

# Gait parameters
string sequence               # leg swing sequence of the paper's fig. 7: "A", "B" or "C"
float64 per                   # fraction of the step time T in which the body moves with all four feet on the ground [-], 0..1
float64 yh                    # lateral body offset from the feet's mid-line while a leg swings [m]
float64 step_duration         # step time T: duration of one step, all three phases [s]
float64 min_zmp_margin        # smallest distance of the planned ZMP inside the support polygon, re-checked at 1 kHz [m]
float64 min_load_share        # smallest share of the vertical contact force that every stance foot can carry, re-checked at 1 kHz [-]

# Solver statistics
float64 solve_time            # wall-clock time of the optimisation [s]
int32 iterations              # number of solver iterations [-]
string solver_status          # solver return status (e.g. "Solve_Succeeded")

# Time series (one entry per sample)
float64[] time                # sample times from the start of execution (the trajectory's header.stamp) [s]
float64[] base_positions      # base position per sample: x, y, z (3 per sample), world frame [m]
float64[] base_orientations   # base orientation per sample: unit quaternion x, y, z, w (4 per sample) [-]
float64[] planned_zmp_x       # planned ZMP x per sample [m]
float64[] planned_zmp_y       # planned ZMP y per sample [m]
float64[] foot_positions      # feet per sample: 4 legs in leg_names order, x, y, z each (12 per sample), world frame [m]
float64[] contact_forces      # planned ground force on each foot per sample: 4 legs in leg_names order, fx, fy, fz each (12 per sample; 0 for swing feet), world frame, ground on robot [N]
uint8[] contact_mask          # one byte per sample: bit i set when leg i of leg_names (lf=0, rf=1, lh=2, rh=3) is in stance [-]
string[] leg_names            # leg order for contact_mask bits: ["lf", "rf", "lh", "rh"]

# HyQ (IIT): example-robot-data's URDF (hyq_no_sensors.urdf) and SRDF, loaded unchanged.  Units:
# radians, N*m, rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: hyq
description: HyQ (IIT Dynamic Legged Systems) from example-robot-data
model:
  example_robot_data: hyq   # example-robot-data 5.0.0: hyq_description/robots/hyq_no_sensors.urdf, srdf/hyq.srdf
# The URDF's legs lf, rf, lh, rh (joints <leg>_haa_joint, <leg>_hfe_joint, <leg>_kfe_joint,
# feet <leg>_foot): the names the loader finds by itself (prefixes LF/RF/LH/RH in any case),
# written out so that a rename in the URDF fails here.  The left legs' haa axes point along -x.
# The URDF orders the legs lf, lh, rf, rh in q: the loader rebuilds the model in the planner's order.
legs:
  lf: {hip_abduction: lf_haa_joint, hip_flexion: lf_hfe_joint, knee: lf_kfe_joint, foot: lf_foot}
  rf: {hip_abduction: rf_haa_joint, hip_flexion: rf_hfe_joint, knee: rf_kfe_joint, foot: rf_foot}
  lh: {hip_abduction: lh_haa_joint, hip_flexion: lh_hfe_joint, knee: lh_kfe_joint, foot: lh_foot}
  rh: {hip_abduction: rh_haa_joint, hip_flexion: rh_hfe_joint, knee: rh_kfe_joint, foot: rh_foot}
standing:
  reference: standing   # the SRDF's: haa -0.2, hfe +-0.75, kfe -+1.5 rad (its base z 0.5775 m is replaced)
# Limits: the URDF's (haa -1.222..0.436; hfe -0.873..1.222 front, -1.222..0.873 hind; kfe
# -2.443..-0.349 front, 0.349..2.443 hind rad; 150 N*m; 12 rad/s).  The kfe ranges keep every
# knee on its standing side (front knees negative, hind knees positive).
# The URDF's foot collision is a sphere of radius 0.02175 m centred on the foot frame.
foot_radius: 0.02175
# The default step command (steps of 1.5 s); bench/bench_robots.py measures it.
command: {length: 0.3, height: 0.07, speed: 0.05}

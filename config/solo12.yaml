# Solo-12 (example-robot-data's URDF and SRDF, loaded unchanged).  Only what the URDF lacks
# or gets wrong is given here: its joint limits are placeholders (+-10 rad, 1000 N*m), so
# these are Solo-12's mechanical range (knees kept on their standing branch) and its actuator
# peak torque (0.025 N*m/A * 12 A * gear 9 = 2.7 N*m).  Units: radians, N*m, rad/s.
name: solo12
description: Solo-12 from example-robot-data (Open Dynamic Robot Initiative)
# legs lf, rf, lh, rh are the URDF's FL, FR, HL, HR
leg_prefixes: {lf: FL, rf: FR, lh: HL, rh: HR}
lower_limit: {front: [-0.9, -1.8, -2.8], hind: [-0.9, -1.8, 0.05]}
upper_limit: {front: [0.9, 1.8, -0.05], hind: [0.9, 1.8, 2.8]}
effort_limit: [2.7, 2.7, 2.7]
velocity_limit: [30.0, 30.0, 30.0]

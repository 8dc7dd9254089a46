# E2 standing (issue 26): the paper's E2 (Modugno et al., Humanoids 2016,
# Sec. V, Fig. 8) done by the whole-body iCub standing on its feet: the iCub
# reaches behind a wall with both hands, under joint-position,
# joint-torque and obstacle-distance constraints, while a floating base stands
# on two soles. Targets, wall, reaching tasks, gains and fitness are those of
# icub_e2.yaml (docs/PAPER.md §1.6 and §6); a centre-of-mass task is added
# and the posture task holds the legs.
#
# Frame: robot.world_frame: l_sole, so every coordinate below is the paper's
# own, in its world frame l_sole (the left sole frame of iCub v2.5, x forward,
# y to the robot's left, z up), as printed:
#   right hand (0.35, -0.15, 0.68), right elbow (0.21, -0.25, 0.68),
#   left hand (0.3, 0.0248, 0.68), left elbow (0.21, 0.1138, 0.68)
#   wall x = 0.25 +- 0.005, y in [-0.178, 0.042], z in [0.45, 1.0]
#     -> centre (0.25, -0.068, 0.725), half extents (0.005, 0.11, 0.275).
# The model's l_sole is the same frame as the paper's: at q0 (legs at 0) it is
# root_link turned 180 deg about z at (0.007282, -0.070175, -0.619438) in
# root_link, the offset of icub_e2.yaml's conversion rule (docs/PAPER.md §6.5;
# `safeprio model assets/robots/icub/icub.urdf` prints the link origins).
# Both soles are flat on the ground at q0: the sole contact frames
# (r_sole_contact, l_sole_contact: the centres of the plates' lower faces,
# axes those of the ankle-roll bodies, root_link's turned 180 deg about z)
# are both at z = -0.629938 in root_link, 10.5 mm below l_sole / r_sole
# (assets/robots/icub/README.md), so the ground is at z = -0.0105 here and
# the seated start (docs/SCENARIOS.md "Standing") leaves l_sole at the
# origin, 1e-9 m off. With the legs straight, as the paper's l_sole assumes,
# every target and the wall are where icub_e2.yaml has them relative to the
# waist.
#
# Deviations from the paper / the authors' code / icub_e2.yaml, on purpose:
# - Robot: the project's 29-DOF whole-body iCub (assets/robots/icub: the
#   upper body of icub_e2.yaml plus 6 joints per leg, iCub v2.5 kinematics,
#   inertias, leg torque limits 55.5 / 37 N m and position limits), with a
#   free-floating base (robot.base: floating) standing on box soles
#   0.1989 x 0.098 x 0.0105 m (Bullet box-box contact, docs/ENGINE.md
#   "Floating base"). The paper bolts the root link to the world.
# - Controller: the multi-task controller on a floating base (docs/ENGINE.md):
#   both soles held by the contact constraint, every task solved inside its
#   null space, torques by projected inverse dynamics on the 29 joints only.
# - Friction mu = 1/3 (contacts.friction), the static friction coefficient
#   the iCub's torque-balancing controller assumes for its feet (robotology,
#   WBI-Toolbox-controllers, torqueBalancing gains.m,
#   forceFrictionCoefficient = 1/3): lower than rubber soles on a floor, so
#   a friction-cone check against it keeps a margin.
# - Start pose q0 and posture target: the paper's 17-vector of icub_e2.yaml
#   (torso 0, right arm [0 30 0 45 0 0 0] deg, left arm [-20 30 0 45 0 0 0]
#   deg) and the 12 leg joints at 0 (legs straight: the pose in which the
#   paper's l_sole coordinates are given). Inside every limit (the knee's
#   upper limit is 0.0698 rad).
# - Centre-of-mass task `com` (type center_of_mass), target the CoM at q0 in
#   l_sole: (0.006123, -0.070948, 0.548987) m, between the soles (their
#   centres at x = 0.031 m, y = 0.004 / -0.144 m; the CoM 2.5 cm behind the
#   soles' centres, 7.4 cm in front of the heels): the com_x, com_y, com_z
#   columns at t = 0 of `safeprio simulate` on this file (--out CSV),
#   0.0061232699, -0.0709479659, 0.5489872964. Gains kp 40 s^-2,
#   kd 90 s^-1: the authors' gains of the iCub tasks other than the hands
#   (elbows and posture, docs/PAPER.md §1.6), so
#   the CoM regulation is as stiff and as damped as the posture that holds
#   the legs (damping ratio 90 / (2 sqrt 40) = 7.1: it returns slowly, with
#   no overshoot). The hands keep the paper's 70 / 110.
# - Priorities: 5 RBFs per task as the paper, 30 parameters (both hands,
#   both elbows, CoM, posture).
# - Constraints: as icub_e2.yaml (joint position and torque limits of the
#   URDF, the same check points against the wall, 3 cm clearance), over 29
#   joints: the fixed base's 77 + 4 x 12 for the legs. A foot that loses contact
#   ends the rollout as diverged (every constraint 1e6, the worst fitness):
#   a fall is a violated rollout.
# - Balance constraints (constraints.balance, docs/SCENARIOS.md "Balance
#   constraints"), 10 more, 135 in all: per sole the CoP at least 1 cm
#   inside the sole's edges (cop_margin 0.01: the CoP region the iCub's
#   torque-balancing controller allows, footSize x in [-0.07, 0.12] m,
#   y in [-0.04, 0.04] m about the sole frame (robotology,
#   WBI-Toolbox-controllers, torqueBalancing gains.m), lies 1.05 cm inside
#   this plate's toe and 0.5 / 1.3 cm inside its sides); the friction cone
#   with mu = 1/3; a normal force of at least 10 N per foot (3 % of
#   m g = 324 N: no foot unloads; that controller's own lower bound fZmin
#   is 1 N); the CoM's ground projection at least 1 cm inside the support
#   polygon of the two soles (com_margin 0.01, as the CoP); and the waist
#   (the root link's origin) at least 0.5 m above the ground
#   (min_base_height: 0.13 m below its standing height 0.630 m; with the
#   torso upright a crouch that deep takes about 90 deg of knee flexion, so
#   it detects a fall, not a reach).
# - Fitness: Eq. 6 as icub_e2.yaml; the effort term sums the squared
#   torques of all 29 joints, so it also counts the legs' (at the start 634
#   of 3613 N^2 m^2 summed, against the clip 3.5e5).
# - Start: only the CoM and posture tasks on (their parameters 14, the
#   others 0): the robot stands still in q0 and holds its CoM (base height
#   unchanged over 20 s, both soles loaded, 164 / 160 N, each CoP 2.5 cm
#   behind its sole's centre): feasible, 0 of 135 constraints violated,
#   phi = -0.3434 (tracking sum 81.18 of the clip 120; the fixed base's
#   -0.3425), measured with
#     safeprio simulate assets/scenarios/icub_e2_standing.yaml \
#       --params 0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,14,14,14,14,14,14,14,14,14,14
name: icub_e2_standing
robot:
  urdf: ../robots/icub/icub.urdf
  world_frame: l_sole    # the paper's coordinates; the sole 10.5 mm above the ground
  base: floating
  actuated_joints: [torso_pitch, torso_roll, torso_yaw,
                    r_shoulder_pitch, r_shoulder_roll, r_shoulder_yaw, r_elbow, r_wrist_prosup, r_wrist_pitch, r_wrist_yaw,
                    l_shoulder_pitch, l_shoulder_roll, l_shoulder_yaw, l_elbow, l_wrist_prosup, l_wrist_pitch, l_wrist_yaw,
                    r_hip_pitch, r_hip_roll, r_hip_yaw, r_knee, r_ankle_pitch, r_ankle_roll,
                    l_hip_pitch, l_hip_roll, l_hip_yaw, l_knee, l_ankle_pitch, l_ankle_roll]
contacts:
  friction: 0.3333333333333333
  ground_height: -0.0105   # the soles' lower faces, 10.5 mm below l_sole
  feet:
    - {frame: r_sole_contact, size: [0.1989, 0.098, 0.0105]}
    - {frame: l_sole_contact, size: [0.1989, 0.098, 0.0105]}
initial_state:
  q_deg: [0, 0, 0,  0, 30, 0, 45, 0, 0, 0,  -20, 30, 0, 45, 0, 0, 0,  0, 0, 0, 0, 0, 0,  0, 0, 0, 0, 0, 0]
tasks:
  - name: right_hand
    type: cartesian_position
    frame: r_hand_dh_frame   # the palm
    target: [0.35, -0.15, 0.68]
    kp: 70
    kd: 110
    lambda: 0
    metric: authors
  - name: right_elbow
    type: cartesian_position
    frame: r_elbow_1
    target: [0.21, -0.25, 0.68]
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
  - name: left_hand
    type: cartesian_position
    frame: l_hand_dh_frame   # the palm
    target: [0.3, 0.0248, 0.68]
    kp: 70
    kd: 110
    lambda: 0
    metric: authors
  - name: left_elbow
    type: cartesian_position
    frame: l_elbow_1
    target: [0.21, 0.1138, 0.68]
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
  - name: com
    type: center_of_mass
    target: [0.006123, -0.070948, 0.548987]   # the CoM at q0
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
  - name: posture
    type: posture
    target_deg: [0, 0, 0,  0, 30, 0, 45, 0, 0, 0,  -20, 30, 0, 45, 0, 0, 0,  0, 0, 0, 0, 0, 0,  0, 0, 0, 0, 0, 0]
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
priorities:
  rbf_per_task: 5
  width: default       # T / (2 (n_r - 1)) = 2.5 s; centres 0, 5, 10, 15, 20 s
  lower: -14
  upper: 14
obstacles:
  - name: wall
    type: box
    center: [0.25, -0.068, 0.725]
    half_extents: [0.005, 0.11, 0.275]
constraints:
  aggregation: integral  # the authors' sum over samples of max(0, g)
  sample_stride: 10
  joint_position: true   # URDF limits
  joint_velocity: false
  torque: true           # URDF effort limits
  obstacle_distance:
    check_points: [r_shoulder_1, r_elbow_1, r_wrist_1, r_hand_dh_frame, head,
                   l_shoulder_1, l_elbow_1, l_wrist_1, l_hand_dh_frame]
    clearance: 0.03
  balance:               # the header's "Balance constraints"
    cop_margin: 0.01       # m inside each sole's edges
    friction_cone: true    # f_t <= mu f_n, mu = 1/3
    min_normal_force: 10   # N per foot, 3 % of m g
    com_margin: 0.01       # m inside the support polygon
    min_base_height: 0.5   # m: the waist 0.13 m below its standing 0.630 m
fitness:
  stride: 100
  terms:
    - {type: tracking, tasks: [right_hand, left_hand], norm: l2, weight: 0.5, clip: 120, scale: 120}
    - {type: effort, weight: 0.5, clip: 3.5e+5, scale: 3.5e+5}
episode:
  duration: 20
  dt: 0.001
  divergence_velocity: 100
  stop_at_first_violation: true
optimizer:
  algorithm: cmaes11-constrained
  budget: 300
  exploration: 0.1
  start: [0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  14, 14, 14, 14, 14,  14, 14, 14, 14, 14]
repetitions: 25
seed: 1

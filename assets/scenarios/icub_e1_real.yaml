# E1 on a full iCub description instead of the project's model: the same
# experiment as icub_e1.yaml (read its comments: frames, targets, wall,
# deviations), with the robot loaded from an iCub v2.5 URDF and its CAD
# meshes through robot.urdf + robot.packages (package://iCub/...).
#
# The description is not part of the repository (CC BY-SA 4.0, large
# meshes). Put (or symlink) its folder -- the one holding model.urdf and
# meshes/ -- at assets/robots/icub_v2_5/, or edit the two paths below.
#
# Differences from icub_e1.yaml:
# - robot: the full description; its 15 other movable joints (neck, legs) are
#   locked at 0, its root_link is the same root frame, and the frames used
#   here (r_hand_dh_frame, r_elbow_1, r_shoulder_1, r_wrist_1, head) exist
#   in it under the same names.
# - torque limits: the description publishes placeholders (50000 N m), so
#   the authors' values (docs/PAPER.md §6.1) are given here explicitly.
name: icub_e1_real
robot:
  urdf: ../robots/icub_v2_5/model.urdf
  packages: {iCub: ../robots/icub_v2_5}
  actuated_joints: [torso_pitch, torso_roll, torso_yaw,
                    r_shoulder_pitch, r_shoulder_roll, r_shoulder_yaw, r_elbow, r_wrist_prosup, r_wrist_pitch, r_wrist_yaw,
                    l_shoulder_pitch, l_shoulder_roll, l_shoulder_yaw, l_elbow, l_wrist_prosup, l_wrist_pitch, l_wrist_yaw]
initial_state:
  q_deg: [0, 0, 0,  0, 30, 0, 45, 0, 0, 0,  -20, 30, 0, 45, 0, 0, 0]
tasks:
  - name: right_hand
    type: cartesian_position
    frame: r_hand_dh_frame   # the palm
    target: [-0.342718, 0.079825, 0.080562]
    kp: 70
    kd: 110
    lambda: 0
    metric: authors
  - name: right_elbow
    type: cartesian_position
    frame: r_elbow_1
    target: [-0.232718, 0.159825, 0.080562]
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
  - name: posture
    type: posture
    target_deg: [0, 0, 0,  0, 30, 0, 45, 0, 0, 0,  -20, 30, 0, 45, 0, 0, 0]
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
    center: [-0.242718, -0.002175, 0.105562]
    half_extents: [0.005, 0.11, 0.275]
constraints:
  aggregation: integral  # the authors' sum over samples of max(0, g)
  sample_stride: 10
  joint_position: true   # URDF limits (docs/PAPER.md §6.1)
  joint_velocity: false
  torque:                # the authors' values (N m), in the joint order above
    limits: [36, 80, 80,  84, 84, 34, 20, 0.45, 0.65, 0.65,  84, 84, 34, 20, 0.45, 0.65, 0.65]
  obstacle_distance:
    # right shoulder, elbow, wrist, palm, head: 5 x 1 wall
    check_points: [r_shoulder_1, r_elbow_1, r_wrist_1, r_hand_dh_frame, head]
    clearance: 0.03
fitness:
  stride: 100
  terms:
    - {type: tracking, task: right_hand, norm: l2, weight: 0.5, clip: 120, scale: 120}
    - {type: effort, weight: 0.5, clip: 3.5e+5, scale: 3.5e+5}
episode:
  duration: 20
  dt: 0.001
  divergence_velocity: 100
  stop_at_first_violation: true
optimizer:
  algorithm: cmaes11-constrained
  # Budget: 300 evaluations per repetition. Measured on E1 (3 repetitions x
  # 150 evaluations, seed 1): the median best fitness rises from -0.231 to
  # -0.113 in the first 25 evaluations, then in steps still at 120-150
  # evaluations (-0.101 at 75, -0.080 at 150), so 150 has not settled; 300
  # doubles the measured horizon and keeps the 25-repetition protocol near
  # 25 x 300 x 0.25 s / 2 threads = 16 min on two free cores.
  budget: 300
  exploration: 0.1       # initial step 0.1 x box width = 2.8
  start: [0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  14, 14, 14, 14, 14]   # only the posture task on
repetitions: 25
seed: 1

# icub_e2_geometry: icub_e2.yaml with whole-geometry obstacle constraints, the
# scenario to start from for a safe solution (docs/GEOMETRY.md). The paper's
# protocol (icub_e2.yaml) keeps its check points only, for fidelity; its bests can
# pass through the wall with a forearm or a hand while every check point
# stays clear. Here, besides the check points, every moving link's collision
# shapes must stay `link_clearance` from every obstacle (the signed GJK/EPA
# distance of the link's hulls). Everything else is as below.
#
# E2 (Modugno et al., Humanoids 2016, Sec. V, Fig. 8): the iCub reaches behind
# a wall with both hands, under joint-position, joint-torque and
# obstacle-distance constraints. Numbers from the paper and the authors' code
# (docs/PAPER.md §1.6 and §6).
#
# Frame: every coordinate below is in the model's root frame (the iCub's
# waist, root_link: x backward, y to the robot's right, z up). The paper and
# the authors' code give them in their world frame l_sole (left sole, legs
# straight); at q = 0 l_sole is root_link turned 180 deg about z, so
#   p_root = (0.007282 - x, -0.070175 - y, z - 0.619438)
# (docs/PAPER.md §6.5; the offset is the left sole's position in root_link,
# from the iCub v2.5 kinematics, checked by tests/engine/model/icub_upper_body_test.cpp).
#   right hand  (0.35, -0.15, 0.68)    -> (-0.342718, 0.079825, 0.060562)
#   right elbow (0.21, -0.25, 0.68)    -> (-0.202718, 0.179825, 0.060562)
#   left hand   (0.3, 0.0248, 0.68)    -> (-0.292718, -0.094975, 0.060562)
#   left elbow  (0.21, 0.1138, 0.68)   -> (-0.202718, -0.183975, 0.060562)
#   wall x = 0.25 +- 0.005, y in [-0.178, 0.042], z in [0.45, 1.0]
#     -> x in [-0.247718, -0.237718], y in [-0.112175, 0.107825],
#        z in [-0.169438, 0.380562]: 22 cm wide, symmetric about the midline
#        (centre y = -2 mm), 24 cm in front of the waist.
#
# Deviations from the paper / the authors' code, on purpose:
# - Robot: the project's 17-DOF upper body (assets/robots/icub_upper_body:
#   iCub v2.5 kinematics and inertias, the authors' torque limits, which are
#   an assumption of that model), fixed root, head and legs rigid.
# - Simulation: fixed 1 ms control and Bullet step (semi-implicit Euler).
# - Posture target and start: the paper's 17-vector in the joint order of the
#   authors' model (docs/PAPER.md §6.5), i.e. torso 0, right arm
#   (shoulder pitch, roll, yaw, elbow, wrist prosup, pitch, yaw)
#   [0 30 0 45 0 0 0] deg, left arm [-20 30 0 45 0 0 0] deg, written here in
#   this file's joint order (robot.actuated_joints). Inside every limit.
# - Clearance 3 cm (the paper) rather than the authors' 1 cm: the check
#   points are on the limbs' axes and the limbs are 2-3 cm in radius, so 3 cm
#   keeps the surfaces off the wall. For the authors' value change
#   `clearance: 0.03` to `clearance: 0.01`.
# - Tracking norm: Euclidean (l2) distance of each palm to its target, as
#   Eq. 6's ||p - p*|| reads; one clip eps_max = 120 on the sum of both
#   hands' errors (the authors' code), scale eps_max; effort clip and scale
#   u_max = 3.5e5 (docs/SCENARIOS.md, "Fitness").
# - Fitness sampled every 100th control step (0.1 s, the authors'
#   simulator-record stride x 10), constraints every 10th (10 ms): with 10 ms
#   fitness samples the clipped tracking term saturates from the start.
# - Start (the authors start from a hand-tuned feasible point): only the
#   posture task on (its parameters 14, the others 0), so the robot holds its
#   start pose q0 = q*: feasible (0 of 77 constraints violated; the wall is
#   24 cm in front of the waist and the torques are the gravity torques),
#   phi = -0.3425.
# - A rollout whose |qd| exceeds 100 rad/s (or turns non-finite) is ended as
#   diverged: every constraint 1e6 and the worst fitness, -1.
name: icub_e2_geometry
robot:
  urdf: ../robots/icub_upper_body/icub_upper_body.urdf
  actuated_joints: [torso_pitch, torso_roll, torso_yaw,
                    r_shoulder_pitch, r_shoulder_roll, r_shoulder_yaw, r_elbow, r_wrist_prosup, r_wrist_pitch, r_wrist_yaw,
                    l_shoulder_pitch, l_shoulder_roll, l_shoulder_yaw, l_elbow, l_wrist_prosup, l_wrist_pitch, l_wrist_yaw]
initial_state:
  q_deg: [0, 0, 0,  0, 30, 0, 45, 0, 0, 0,  -20, 30, 0, 45, 0, 0, 0]
tasks:
  - name: right_hand
    type: cartesian_position
    frame: r_hand_dh_frame   # the palm
    target: [-0.342718, 0.079825, 0.060562]
    kp: 70
    kd: 110
    lambda: 0
    metric: authors
  - name: right_elbow
    type: cartesian_position
    frame: r_elbow_1
    target: [-0.202718, 0.179825, 0.060562]
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
  - name: left_hand
    type: cartesian_position
    frame: l_hand_dh_frame   # the palm
    target: [-0.292718, -0.094975, 0.060562]
    kp: 70
    kd: 110
    lambda: 0
    metric: authors
  - name: left_elbow
    type: cartesian_position
    frame: l_elbow_1
    target: [-0.202718, -0.183975, 0.060562]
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
  torque: true           # URDF effort limits (the authors' values)
  obstacle_distance:
    # right shoulder, elbow, wrist, palm, head, left shoulder, elbow, wrist,
    # palm: 9 x 1 wall
    check_points: [r_shoulder_1, r_elbow_1, r_wrist_1, r_hand_dh_frame, head,
                   l_shoulder_1, l_elbow_1, l_wrist_1, l_hand_dh_frame]
    # and every link's collision shapes (the 17 bodies) x 1 wall: 1 cm between
    # the surfaces (the check points keep the paper's 3 cm on the limbs' axes)
    links: all
    clearance: 0.03
    link_clearance: 0.01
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
  # Budget: 300 evaluations per repetition. Measured on E2 (3 repetitions x
  # 150 evaluations, seed 1): the median best fitness rises from -0.343 to
  # -0.218 in the first 25 evaluations, then slowly (-0.195 at 75, -0.182 at
  # 100, -0.179 at 150; E1 likewise still gains at 150), so 150 has not
  # settled; 300 doubles the measured horizon and keeps the 25-repetition
  # protocol near 25 x 300 x 0.3 s / 2 threads = 20 min on two free cores.
  budget: 300
  exploration: 0.1       # initial step 0.1 x box width = 2.8
  start: [0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  14, 14, 14, 14, 14]   # only the posture task on
repetitions: 25
seed: 1

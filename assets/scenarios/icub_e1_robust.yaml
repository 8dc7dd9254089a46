# E1 under domain randomization (docs/ROBUSTNESS.md): the iCub E1 experiment
# of icub_e1.yaml unchanged, plus a robustness section. Every candidate is
# rolled out K = 8 times: rollout 0 on the nominal robot, rollouts 1-7 on
# perturbed robots drawn once from robustness.seed (the same 7 for every
# candidate):
# - link masses (and inertias) x (1 + U(-0.1, 0.1)) in the simulated plant,
#   while the controller keeps the nominal model (a model error);
# - start posture q0 + U(-2, 2) deg per joint;
# - a one-step actuation delay in half of the rollouts (probability 0.5);
# - N(0, 0.02^2) N m torque noise on every joint at every step;
# - the wall moved by U(-5, 5) mm along each axis.
# A candidate is feasible only when all 8 rollouts are; the fitness is the
# mean over the 8. The budget counts candidates: 125 x 8 = 1000 rollouts, the
# same rollout budget as the nominal run of docs/ROBUSTNESS.md (this file with
# rollouts: 1 and budget: 1000). One repetition (the comparison of
# docs/ROBUSTNESS.md); icub_e1.yaml's start (the posture task alone on) is
# feasible on all 8 rollouts.
#
# E1 (Modugno et al., Humanoids 2016, Sec. V, Fig. 8): the iCub reaches behind
# a wall with its right hand, under joint-position, joint-torque and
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
#   right hand  (0.35, -0.15, 0.70) -> (-0.342718, 0.079825, 0.080562)
#   right elbow (0.24, -0.23, 0.70) -> (-0.232718, 0.159825, 0.080562)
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
# - Tracking norm: Euclidean (l2) distance of the palm to its target, as
#   Eq. 5's ||p - p*|| reads; clip and scale eps_max = 120, effort clip and
#   scale u_max = 3.5e5 (docs/SCENARIOS.md, "Fitness").
# - Fitness sampled every 100th control step (0.1 s, the authors'
#   simulator-record stride x 10), constraints every 10th (10 ms): with 10 ms
#   fitness samples the clipped tracking term saturates from the start.
# - Start (the authors start from a hand-tuned feasible point): only the
#   posture task on (its parameters 14, the others 0), so the robot holds its
#   start pose q0 = q*: feasible (0 of 73 constraints violated; the wall is
#   24 cm in front of the waist and the torques are the gravity torques),
#   phi = -0.2312.
# - A rollout whose |qd| exceeds 100 rad/s (or turns non-finite) is ended as
#   diverged: every constraint 1e6 and the worst fitness, -1.
name: icub_e1_robust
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
  torque: true           # URDF effort limits (the authors' values)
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
  budget: 125            # candidates; x 8 rollouts = 1000 rollouts
  exploration: 0.1       # initial step 0.1 x box width = 2.8
  start: [0, 0, 0, 0, 0,  0, 0, 0, 0, 0,  14, 14, 14, 14, 14]   # only the posture task on
robustness:
  rollouts: 8            # K, rollout 0 the nominal robot
  seed: 1
  fitness: mean
  mass: 0.1              # relative
  q0_deg: 2
  delay: 0.5
  torque_noise: 0.02     # N m
  obstacles: 0.005       # m
repetitions: 1
seed: 1

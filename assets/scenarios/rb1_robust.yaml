# RB1 under domain randomization (docs/ROBUSTNESS.md): the RB1 scenario of
# rb1.yaml unchanged, plus a robustness section. Every candidate is rolled out
# K = 8 times: rollout 0 on the nominal robot, rollouts 1-7 on perturbed
# robots drawn once from robustness.seed (the same 7 for every candidate):
# - link masses (and inertias) x (1 + U(-0.1, 0.1)) in the simulated plant,
#   while the controller keeps the nominal model (a model error);
# - start posture q0 + U(-2, 2) deg per joint;
# - a one-step actuation delay in half of the rollouts (probability 0.5);
# - N(0, 0.02^2) N m torque noise on every joint at every step;
# - the wall moved by U(-5, 5) mm along each axis.
# A candidate is feasible only when all 8 rollouts are; the fitness is the
# mean over the 8. The budget counts candidates: 250 x 8 = 2000 rollouts,
# the same rollout budget as the nominal run of docs/ROBUSTNESS.md (this file
# with rollouts: 1 and budget: 2000). The start has the posture task on as
# well as the elbow task: with the elbow task alone (rb1.yaml's start) the
# other joints are held by nothing but the nominal gravity compensation, and
# 10 % heavier links drift into their limits, so that start is not feasible
# on all 8 rollouts (which cmaes11-constrained needs).
name: rb1_robust
robot:
  urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf
initial_state:
  q_deg: [0, 90, 0, -90, 0, 90, 0]
  qd: [0, 0, 0, 0, 0, 0, 0]
tasks:
  - name: end_effector
    type: cartesian_position
    frame: ee
    target: [-0.001, -0.694, 0.714]
    kp: 70
    kd: 110
    lambda: 0          # the authors' unregularized branch: u = M A+ b
    metric: authors
  - name: elbow
    type: cartesian_position
    frame: dh_frame_4  # the elbow; its position Jacobian has rank 2
    target: [-0.179, -0.326, 0.457]
    kp: 40
    kd: 90
    lambda: 0
    metric: authors
  - name: posture
    type: posture
    target_deg: [-90, 90, 0, -90, 0, 0, 0]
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
    center: [0.125, -0.5, 0.725]
    half_extents: [0.175, 0.005, 0.275]   # x in [-0.05, 0.30], z in [0.45, 1.0]
constraints:
  aggregation: integral  # the authors' sum over samples of max(0, g)
  sample_stride: 10
  joint_position: true   # URDF limits +-[170, 120, 170, 120, 170, 120, 170] deg
  joint_velocity: false
  torque:
    limits: [320, 320, 176, 176, 110, 40, 40]  # the authors' RB1 values (N m)
  obstacle_distance:
    # End effector, origins of DH frames 6, 5 (the wrist centre, twice, as the
    # authors had it) and 4 (the elbow).
    check_points: [ee, dh_frame_6, dh_frame_5, dh_frame_4]
    clearance: 0.01
fitness:
  stride: 10
  terms:
    - {type: tracking, task: end_effector, norm: l1, weight: 0.5, clip: 4000, scale: 4000}
    - {type: effort, weight: 0.5, clip: 1.0e+7, scale: 1.0e+7}
episode:
  duration: 20
  dt: 0.001
  divergence_velocity: 100
  stop_at_first_violation: true
optimizer:
  algorithm: cmaes11-constrained
  budget: 250            # candidates; x 8 rollouts = 2000 rollouts
  exploration: 0.1       # initial step 0.1 x box width = 2.8
  start: [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 14, 14, 14, 14, 14]   # elbow and posture on: feasible on all 8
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

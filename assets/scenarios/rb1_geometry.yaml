# rb1_geometry: rb1.yaml with whole-geometry obstacle constraints, the
# scenario to start from for a safe solution (docs/GEOMETRY.md). The paper's
# protocol (rb1.yaml) keeps its check points only, for fidelity; its bests can
# pass through the wall with a forearm or a hand while every check point
# stays clear. Here, besides the check points, every moving link's collision
# shapes must stay `link_clearance` from every obstacle (the signed GJK/EPA
# distance of the link's hulls). Everything else is as below.
#
# RB1 (Modugno et al., Humanoids 2016, Sec. IV): a KUKA LWR4+ reaches behind
# a wall with its end effector, under joint-position, joint-torque and
# obstacle-distance constraints. Numbers from the paper and the authors' code
# (docs/PAPER.md §1.6, §2 and §5).
#
# Deviations from the paper / the authors' code, on purpose:
# - Simulation: fixed 1 ms control and Bullet step (semi-implicit), instead of
#   the authors' variable-step ode45 sampled every 1 ms.
# - Robot: the project's LWR4+ URDF (DH frames, the authors' link masses, but
#   physically plausible inertias instead of their placeholders); see
#   assets/robots/kuka_lwr4. Joint angles are in the DH convention, as the
#   authors'.
# - The wall is a box 1 cm thick centred on the authors' plane y = -0.5 m, so
#   distances are measured to its surface, 5 mm in front of the plane.
# - Constraint samples and fitness sums are taken at control steps
#   k = 0, 10, 20, ... < 20000 (every 10th sample, the authors' stride);
#   the torque sampled at step k is the one applied during that step.
# - A rollout whose |qd| exceeds 100 rad/s (or turns non-finite) is ended as
#   diverged: every constraint 1e6 and the worst fitness, -1.
name: rb1_geometry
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
    links: all           # and every link's collision shapes x 1 wall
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
  budget: 400            # the authors' RB scripts (the paper: 5000)
  exploration: 0.1       # initial step 0.1 x box width = 2.8
  start: [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 0, 0, 0, 0, 0]   # only the elbow task on
repetitions: 1
seed: 1

name: corpus_disturbance_negative_duration
robot:
  urdf: ../../../assets/robots/kuka_lwr4/kuka_lwr4.urdf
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
    lambda: 0
    metric: authors
  - name: elbow
    type: cartesian_position
    frame: dh_frame_4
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
  width: default
  lower: -14
  upper: 14
obstacles:
  - name: wall
    type: box
    center: [0.125, -0.5, 0.725]
    half_extents: [0.175, 0.005, 0.275]
disturbances:
  - {link: link_3, force: [10, 0, 0], start: 0.1, duration: -0.05}
constraints:
  aggregation: integral
  sample_stride: 10
  joint_position: true
  joint_velocity: false
  torque:
    limits: [320, 320, 176, 176, 110, 40, 40]
  obstacle_distance:
    check_points: [ee, dh_frame_6, dh_frame_5, dh_frame_4]
    clearance: 0.01
fitness:
  stride: 10
  terms:
    - {type: tracking, task: end_effector, norm: l1, weight: 0.5, clip: 4000, scale: 4000}
    - {type: effort, weight: 0.5, clip: 1.0e+7, scale: 1.0e+7}
episode:
  duration: 0.2
  dt: 0.001
  divergence_velocity: 100
  stop_at_first_violation: true
optimizer:
  algorithm: cmaes11-constrained
  budget: 400
  exploration: 0.1
  start: [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 0, 0, 0, 0, 0]
repetitions: 1
seed: 1

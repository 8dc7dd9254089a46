# The scenario of the meshlink cases (tests/cli/bad_input_corpus_itest.cpp):
# a valid 0.1 s reach of two_link.urdf whose only check point is link
# 'lower'. The test writes it with {urdf} the case's URDF (a fault in a mesh
# of link 'upper', which no constraint uses) and {meshes} tests/corpus/mesh.
name: corpus_two_link
robot:
  urdf: {urdf}
  packages:
    corpus_meshes: {meshes}
initial_state:
  q: [0.1, 0.2]
tasks:
  - name: tip
    type: cartesian_position
    frame: lower
    target: [0.2, 0.0, 0.8]
    kp: 20
    kd: 10
  - name: posture
    type: posture
    target: [0.0, 0.0]
    kp: 10
    kd: 5
priorities:
  rbf_per_task: 2
obstacles:
  - name: ball
    type: sphere
    center: [1.5, 0.0, 0.0]
    radius: 0.1
constraints:
  joint_position: true
  obstacle_distance:
    check_points: [lower]
    clearance: 0.01
fitness:
  terms:
    - {type: tracking, task: tip, norm: l2, weight: 1}
episode:
  duration: 0.1
  dt: 0.001
optimizer:
  algorithm: cmaes11-constrained
  budget: 2
repetitions: 1
seed: 1

# An anchor used inside its own value: the list contains itself, so it nests
# without end (a reader that follows it runs out of stack).
name: corpus_self_alias
robot:
  urdf: ../../../assets/robots/kuka_lwr4/kuka_lwr4.urdf
optimizer:
  options:
    loop: &loop [1, *loop]

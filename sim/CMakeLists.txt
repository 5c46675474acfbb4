softlab_add_module(sim
  src/elasticity.cc
  src/bullet_world.cc
  src/stretch.cc
  src/stretch_batch.cc
  src/robot.cc
  src/robot_world.cc
  src/rigid_tree.cc
  src/gait.cc
  src/soft_robot.cc
  src/soft_world.cc
  src/peristaltic_wave.cc
  src/fem_body.cc
  src/reduced_body.cc
  src/soft_reduction.cc
  src/reduced_file.cc
  src/held_factor.cc)
target_link_libraries(softlab_sim PUBLIC softlab::core softlab::meshing Eigen3::Eigen PRIVATE softlab_bullet softlab_cholmod)

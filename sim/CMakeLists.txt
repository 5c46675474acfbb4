softlab_add_module(sim
  src/tet_mesh.cc
  src/elasticity.cc
  src/bullet_world.cc
  src/stretch.cc
  src/stretch_batch.cc)
target_link_libraries(softlab_sim PUBLIC softlab::core Eigen3::Eigen PRIVATE softlab_bullet)
# Bullet's own headers trip -Wmaybe-uninitialized when their templates are instantiated here.
set_source_files_properties(src/bullet_world.cc src/stretch.cc PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

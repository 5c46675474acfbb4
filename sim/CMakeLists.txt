add_library(softlab_sim
  src/tet_mesh.cc
  src/elasticity.cc
  src/bullet_world.cc
  src/stretch.cc
  src/stretch_batch.cc)
add_library(softlab::sim ALIAS softlab_sim)
target_include_directories(softlab_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(softlab_sim PUBLIC softlab::core Eigen3::Eigen PRIVATE softlab_bullet)
# Bullet's own headers trip -Wmaybe-uninitialized when their templates are instantiated here.
set_source_files_properties(src/bullet_world.cc src/stretch.cc PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

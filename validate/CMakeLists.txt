softlab_add_module(validate
  src/c3d.cc
  src/mocap_csv.cc
  src/compare.cc
  src/synthetic_log.cc)
target_link_libraries(softlab_validate PUBLIC softlab::core Eigen3::Eigen)

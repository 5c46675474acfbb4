add_executable(softlab
  main.cc
  app.cc
  synthesize_command.cc
  compare_command.cc
  stretch_flags.cc
  list_flags.cc
  mesh_command.cc
  calibrate_command.cc
  stretch_command.cc
  sweep_command.cc
  demo_command.cc
  robot_flags.cc
  evolve_command.cc
  replay_command.cc
  mocap_command.cc
  validate_command.cc
  identify_command.cc
  caterpillar_command.cc
  reduce_command.cc)
target_compile_definitions(softlab PRIVATE SOFTLAB_VERSION="${PROJECT_VERSION}" SOFTLAB_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(softlab PRIVATE softlab::core softlab::meshing softlab::sim softlab::calib softlab::evolve softlab::validate softlab::reports CLI11::CLI11)
softlab_sanitizer_options(softlab)

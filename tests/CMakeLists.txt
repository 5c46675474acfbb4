include(GoogleTest)

# softlab_test(<name> <source> <libraries...>): one test executable, its tests discovered.
function(softlab_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Where the project (and ../shared/data beside it) and the built CLI are.
  target_compile_definitions(${name} PRIVATE
    SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SOFTLAB_BIN="$<TARGET_FILE:softlab>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

softlab_test(core_units_test core/units_test.cc softlab::core)
softlab_test(core_io_test core/io_test.cc softlab::core)
softlab_test(core_parallel_test core/parallel_test.cc softlab::core)
softlab_test(meshing_tet_mesh_test meshing/tet_mesh_test.cc softlab::meshing)
softlab_test(sim_elasticity_test sim/elasticity_test.cc softlab::sim)
softlab_test(sim_stretch_options_test sim/stretch_options_test.cc softlab::sim)
softlab_test(sim_stretch_fem_test sim/stretch_fem_test.cc softlab::sim)
softlab_test(sim_stretch_pbd_test sim/stretch_pbd_test.cc softlab::sim)
softlab_test(reports_plot_test reports/plot_test.cc softlab::reports opencv_core opencv_imgcodecs)
softlab_test(reports_stretch_files_test reports/stretch_files_test.cc softlab::reports nlohmann_json::nlohmann_json)
softlab_test(cli_test cli/cli_test.cc softlab::meshing nlohmann_json::nlohmann_json)
add_dependencies(cli_test softlab)
softlab_test(meshing_surface_io_test meshing/surface_io_test.cc softlab::meshing)
softlab_test(meshing_mesher_test meshing/mesher_test.cc softlab::meshing)
softlab_test(meshing_tet_io_test meshing/tet_io_test.cc softlab::meshing softlab_bullet)

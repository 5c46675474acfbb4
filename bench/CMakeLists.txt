# Benchmarks: speed is measured here, never asserted in a test.
add_executable(stretch_compare stretch_compare.cc)
target_link_libraries(stretch_compare PRIVATE softlab::sim softlab_bullet)

add_executable(pbd_throughput_bench pbd_throughput_bench.cc)
target_link_libraries(pbd_throughput_bench PRIVATE softlab::sim benchmark::benchmark)
add_executable(mesh_compare mesh_compare.cc)
target_link_libraries(mesh_compare PRIVATE softlab::meshing)
target_include_directories(mesh_compare PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mesh_compare PRIVATE
  SOFTLAB_BIN="$<TARGET_FILE:softlab>" SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(calibrate_bench calibrate_bench.cc)
target_link_libraries(calibrate_bench PRIVATE softlab::calib softlab::sim)
target_include_directories(calibrate_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(calibrate_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(evolve_bench evolve_bench.cc)
target_link_libraries(evolve_bench PRIVATE softlab::evolve softlab::sim)
target_compile_definitions(evolve_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(mocap_bench mocap_bench.cc)
target_link_libraries(mocap_bench PRIVATE softlab::validate)
target_include_directories(mocap_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mocap_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(caterpillar_bench caterpillar_bench.cc)
target_link_libraries(caterpillar_bench PRIVATE softlab::evolve softlab::sim softlab::meshing)
target_compile_definitions(caterpillar_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(caterpillar_wave caterpillar_wave.cc)
target_link_libraries(caterpillar_wave PRIVATE softlab::sim)
target_compile_definitions(caterpillar_wave PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Benchmarks: speed is measured here, never asserted in a test.
add_executable(stretch_compare stretch_compare.cc)
target_link_libraries(stretch_compare PRIVATE softlab::sim softlab_bullet nlohmann_json::nlohmann_json)
target_include_directories(stretch_compare PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(stretch_compare PRIVATE SOFTLAB_BIN="$<TARGET_FILE:softlab>")
add_dependencies(stretch_compare softlab)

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
target_link_libraries(caterpillar_bench PRIVATE softlab::evolve softlab::sim softlab::meshing softlab::validate)
target_compile_definitions(caterpillar_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(caterpillar_wave caterpillar_wave.cc)
target_link_libraries(caterpillar_wave PRIVATE softlab::sim)
target_compile_definitions(caterpillar_wave PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# MuJoCo's model of the lumped robots beside softlab's engines: only where
# Debian's libmujoco-dev is installed.
find_package(mujoco QUIET)
if(mujoco_FOUND)
  # Debian's package (2.2.2-3) names /usr/include/libqhull_r/ among its include
  # folders without depending on libqhull-dev; MuJoCo's own headers do not need
  # it, so folders that do not exist are dropped.
  get_target_property(SOFTLAB_MUJOCO_INCLUDES mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(SOFTLAB_MUJOCO_EXISTING_INCLUDES "")
  foreach(dir IN LISTS SOFTLAB_MUJOCO_INCLUDES)
    if(EXISTS "${dir}")
      list(APPEND SOFTLAB_MUJOCO_EXISTING_INCLUDES "${dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${SOFTLAB_MUJOCO_EXISTING_INCLUDES}")
  add_executable(lumped_peer lumped_peer.cc)
  target_link_libraries(lumped_peer PRIVATE softlab::sim mujoco::mujoco)
  target_compile_definitions(lumped_peer PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
else()
  message(STATUS "softlab: MuJoCo not found (apt-get install libmujoco-dev); bench/lumped_peer is not built")
endif()

add_executable(identify_bench identify_bench.cc)
target_link_libraries(identify_bench PRIVATE softlab::calib)
target_compile_definitions(identify_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(reduced_bench reduced_bench.cc)
target_link_libraries(reduced_bench PRIVATE softlab::sim softlab::reports)
target_compile_definitions(reduced_bench PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(process_compare process_compare.cc)
target_link_libraries(process_compare PRIVATE softlab::validate)
target_include_directories(process_compare PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(process_compare PRIVATE
  SOFTLAB_BIN="$<TARGET_FILE:softlab>" SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(process_compare softlab)

add_executable(caterpillar_mesh_study caterpillar_mesh_study.cc)
target_link_libraries(caterpillar_mesh_study PRIVATE softlab::evolve softlab::sim softlab::meshing softlab::validate)
target_compile_definitions(caterpillar_mesh_study PRIVATE SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

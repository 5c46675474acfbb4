# Fuzz targets of every reader softlab has (see fuzz_target.h for the
# contract). In every build: fuzz_replay_<name> runs the target over its kept
# inputs, seeds/<name> (which must read) and regressions/<name> (inputs that
# once broke the contract). With SOFTLAB_FUZZ (clang): fuzz_<name>, a
# libFuzzer binary, and a ctest fuzz_run.<name> that fuzzes it for
# SOFTLAB_FUZZ_SECONDS from those inputs.
set(SOFTLAB_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz_run.<name> test fuzzes")

# softlab_fuzz_target(<name> <source> <variant> <libraries...>)
function(softlab_fuzz_target name source variant)
  set(definitions SOFTLAB_FUZZ_VARIANT="${variant}" SOFTLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${name})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  add_executable(fuzz_replay_${name} ${source} replay_main.cc)
  target_link_libraries(fuzz_replay_${name} PRIVATE ${ARGN})
  target_compile_definitions(fuzz_replay_${name} PRIVATE ${definitions})
  softlab_sanitizer_options(fuzz_replay_${name})
  add_test(NAME fuzz_replay.${name}.seeds COMMAND fuzz_replay_${name} --valid ${seeds})
  if(EXISTS ${regressions})
    add_test(NAME fuzz_replay.${name}.regressions COMMAND fuzz_replay_${name} ${regressions})
  endif()
  if(SOFTLAB_FUZZ)
    add_executable(fuzz_${name} ${source})
    target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
    target_compile_definitions(fuzz_${name} PRIVATE ${definitions})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    softlab_sanitizer_options(fuzz_${name})
    add_test(NAME fuzz_run.${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer $<TARGET_FILE:fuzz_${name}> ${SOFTLAB_FUZZ_SECONDS}
                     ${CMAKE_BINARY_DIR}/fuzz/${name} ${seeds} ${regressions})
  endif()
endfunction()

foreach(format obj off stl ply)
  softlab_fuzz_target(${format} surface_fuzz.cc ${format} softlab::meshing)
endforeach()
foreach(format tetgen tet medit vtk gmsh)
  softlab_fuzz_target(${format} tet_fuzz.cc ${format} softlab::meshing)
endforeach()
softlab_fuzz_target(calibration_csv material_test_fuzz.cc csv softlab::calib)
foreach(format c3d nexus trace)
  softlab_fuzz_target(${format} mocap_fuzz.cc ${format} softlab::validate)
endforeach()
foreach(file material robot soft_robot genome soft_genome checkpoint)
  softlab_fuzz_target(${file} json_fuzz.cc ${file} softlab::calib softlab::evolve softlab::sim)
endforeach()

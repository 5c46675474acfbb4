# Fuzz targets of every reader softlab has (see fuzz_target.h for the
# contract). In every build: fuzz_replay_<name> runs the target over its kept
# inputs, seeds/<name> (which must read) and regressions/<name> (inputs that
# once broke the contract). With SOFTLAB_FUZZ (clang): fuzz_<name>, a
# libFuzzer binary, and a ctest fuzz_run.<name> that fuzzes it from those
# inputs for a fixed number of executions (run_fuzzer): about 30 s each on
# this project's 2-core machine, the same inputs on every rerun.

# softlab_fuzz_target(<name> <source> <variant> <runs> <libraries...>)
function(softlab_fuzz_target name source variant runs)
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
    # Targets with JSON seeds get the JSON dictionary (as in bench/fuzz_plateau.sh).
    file(GLOB json_seeds ${seeds}/*.json)
    set(options)
    if(json_seeds)
      set(options -dict=${CMAKE_CURRENT_SOURCE_DIR}/json.dict)
    endif()
    add_test(NAME fuzz_run.${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer $<TARGET_FILE:fuzz_${name}> ${runs}
                     ${CMAKE_BINARY_DIR}/fuzz/${name} ${options} ${seeds} ${regressions})
  endif()
endfunction()

# Executions per fuzz_run: what 30 s from the kept inputs gave with seed 1 in
# the sanitized build, rounded down (bench/fuzz_plateau.sh for longer runs).
set(json_libraries softlab::calib softlab::evolve softlab::sim)
softlab_fuzz_target(obj surface_fuzz.cc obj 560000 softlab::meshing)
softlab_fuzz_target(off surface_fuzz.cc off 900000 softlab::meshing)
softlab_fuzz_target(stl surface_fuzz.cc stl 460000 softlab::meshing)
softlab_fuzz_target(ply surface_fuzz.cc ply 680000 softlab::meshing)
softlab_fuzz_target(tetgen tet_fuzz.cc tetgen 700000 softlab::meshing)
softlab_fuzz_target(tet tet_fuzz.cc tet 560000 softlab::meshing)
softlab_fuzz_target(medit tet_fuzz.cc medit 240000 softlab::meshing)
softlab_fuzz_target(vtk tet_fuzz.cc vtk 220000 softlab::meshing)
softlab_fuzz_target(gmsh tet_fuzz.cc gmsh 200000 softlab::meshing)
softlab_fuzz_target(calibration_csv material_test_fuzz.cc csv 120000 softlab::calib)
softlab_fuzz_target(c3d mocap_fuzz.cc c3d 72000 softlab::validate)
softlab_fuzz_target(nexus mocap_fuzz.cc nexus 340000 softlab::validate)
softlab_fuzz_target(trace mocap_fuzz.cc trace 240000 softlab::validate)
softlab_fuzz_target(material json_fuzz.cc material 380000 ${json_libraries})
softlab_fuzz_target(robot json_fuzz.cc robot 130000 ${json_libraries})
softlab_fuzz_target(soft_robot json_fuzz.cc soft_robot 69000 ${json_libraries})
softlab_fuzz_target(genome json_fuzz.cc genome 170000 ${json_libraries})
softlab_fuzz_target(soft_genome json_fuzz.cc soft_genome 49000 ${json_libraries})
softlab_fuzz_target(checkpoint json_fuzz.cc checkpoint 290000 ${json_libraries})
softlab_fuzz_target(reduced json_fuzz.cc reduced 20000 ${json_libraries})

find_package(Ceres REQUIRED)
softlab_add_module(calib src/test_data.cc src/tensile_fit.cc src/material_file.cc src/simulation_fit.cc src/ringdown_fit.cc
  src/fit_statistics.cc src/synthetic_tests.cc src/identify.cc src/discretisation.cc)
target_link_libraries(softlab_calib PUBLIC softlab::core softlab::sim softlab::validate softlab::evolve PRIVATE Ceres::ceres nlohmann_json::nlohmann_json)
# Ceres' autodiff headers trip GCC 12's -Warray-bounds (a false positive in its jet arrays).
set_source_files_properties(src/tensile_fit.cc src/ringdown_fit.cc PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)

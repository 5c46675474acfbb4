find_package(Ceres REQUIRED)
softlab_add_module(calib src/test_data.cc src/tensile_fit.cc src/material_file.cc)
target_link_libraries(softlab_calib PUBLIC softlab::core PRIVATE Ceres::ceres nlohmann_json::nlohmann_json)

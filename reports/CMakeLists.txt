add_library(softlab_reports src/plot.cc src/stretch_figures.cc src/stretch_files.cc)
add_library(softlab::reports ALIAS softlab_reports)
target_include_directories(softlab_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(softlab_reports
  PUBLIC softlab::core softlab::sim
  PRIVATE nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)

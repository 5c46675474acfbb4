softlab_add_module(reports src/plot.cc src/stretch_figures.cc src/stretch_files.cc src/gait_video.cc src/html.cc)
target_link_libraries(softlab_reports
  PUBLIC softlab::core softlab::sim
  PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

softlab_add_module(reports src/plot.cc src/stretch_figures.cc src/stretch_files.cc src/gait_video.cc src/html.cc
  src/raster.cc)
target_link_libraries(softlab_reports PUBLIC softlab::core softlab::sim PRIVATE nlohmann_json::nlohmann_json)
# OpenCV draws and encodes the images and videos from its plug-in (src/raster.h), so that only a command that
# writes one loads OpenCV's libraries.
softlab_add_plugin(opencv src/opencv_plugin.cc)
target_link_libraries(softlab_plugin_opencv PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
add_dependencies(softlab_reports softlab_plugin_opencv)

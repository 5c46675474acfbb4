add_library(softlab_core
  src/error.cc
  src/units.cc
  src/io.cc
  src/parallel.cc)
add_library(softlab::core ALIAS softlab_core)
target_include_directories(softlab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(softlab_core PUBLIC Threads::Threads)

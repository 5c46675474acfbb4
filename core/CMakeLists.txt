softlab_add_module(core
  src/error.cc
  src/units.cc
  src/io.cc
  src/parallel.cc)
target_link_libraries(softlab_core PUBLIC Threads::Threads)

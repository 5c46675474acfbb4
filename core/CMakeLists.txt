softlab_add_module(core
  src/error.cc
  src/units.cc
  src/io.cc
  src/parallel.cc
  src/sha256.cc
  src/json.cc
  src/random.cc)
target_link_libraries(softlab_core PUBLIC Threads::Threads nlohmann_json::nlohmann_json)

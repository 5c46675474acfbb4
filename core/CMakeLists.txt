softlab_add_module(core
  src/error.cc
  src/units.cc
  src/io.cc
  src/parallel.cc
  src/sha256.cc
  src/json.cc
  src/random.cc
  src/plugin.cc)
target_link_libraries(softlab_core PUBLIC Threads::Threads nlohmann_json::nlohmann_json)
# Where the build puts its plug-ins (core/plugin.h), found beside the executables' folders.
set(SOFTLAB_PLUGIN_DIR ${PROJECT_BINARY_DIR}/lib/softlab CACHE INTERNAL "")
target_compile_definitions(softlab_core PRIVATE SOFTLAB_PLUGIN_DIR="${SOFTLAB_PLUGIN_DIR}")
target_link_libraries(softlab_core PUBLIC ${CMAKE_DL_LIBS})

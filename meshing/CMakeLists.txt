# The only module that includes CGAL, in two translation units (cgal_*.cc):
# each takes 1-2 minutes and several GB of memory to compile.
find_package(CGAL REQUIRED)
softlab_add_module(meshing
  src/text_reader.cc
  src/surface_io.cc
  src/surface_check.cc
  src/tet_mesh.cc
  src/embedding.cc
  src/size_field.cc
  src/quality.cc
  src/features.cc
  src/tet_io.cc
  src/cgal_repair.cc
  src/cgal_mesher.cc)
target_link_libraries(softlab_meshing
  PUBLIC softlab::core Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json CGAL::CGAL)
# Keep CGAL's own warnings out of the build log.
set_source_files_properties(src/cgal_repair.cc src/cgal_mesher.cc PROPERTIES COMPILE_OPTIONS "-w")

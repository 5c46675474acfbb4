# The only module that will include CGAL; the surface readers need only Eigen.
softlab_add_module(meshing src/surface_io.cc)
target_link_libraries(softlab_meshing PUBLIC softlab::core Eigen3::Eigen)

softlab_add_module(evolve
  src/genetic_algorithm.cc
  src/evolution.cc
  src/gait_genome.cc
  src/spiking_network.cc
  src/soft_gait.cc
  src/mpi_pool.cc
  src/run_comparison.cc)
target_link_libraries(softlab_evolve PUBLIC softlab::core softlab::sim)
if(SOFTLAB_WITH_MPI)
  # Open MPI is loaded from its plug-in (src/mpi_transport.h) by a run with --mpi only.
  softlab_add_plugin(mpi src/mpi_plugin.cc)
  target_link_libraries(softlab_plugin_mpi PRIVATE MPI::MPI_CXX)
  add_dependencies(softlab_evolve softlab_plugin_mpi)
  target_compile_definitions(softlab_evolve PUBLIC SOFTLAB_WITH_MPI=1)
else()
  target_compile_definitions(softlab_evolve PUBLIC SOFTLAB_WITH_MPI=0)
endif()

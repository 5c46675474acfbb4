softlab_add_module(evolve
  src/genetic_algorithm.cc
  src/evolution.cc
  src/gait_genome.cc
  src/spiking_network.cc
  src/soft_gait.cc)
target_link_libraries(softlab_evolve PUBLIC softlab::core softlab::sim)

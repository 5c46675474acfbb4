# Benchmarks: speed is measured here, never asserted in a test.
add_executable(stretch_compare stretch_compare.cc)
target_link_libraries(stretch_compare PRIVATE softlab::sim softlab_bullet)

add_executable(pbd_throughput_bench pbd_throughput_bench.cc)
target_link_libraries(pbd_throughput_bench PRIVATE softlab::sim benchmark::benchmark)

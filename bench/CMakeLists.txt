# Benchmarks (Google Benchmark). Figures and the commands that made them: docs/performance.md.
find_package(benchmark REQUIRED)

add_executable(bench_nn bench_nn.cpp)
target_link_libraries(bench_nn PRIVATE cbtrl::nn cbtrl::rl benchmark::benchmark cbtrl::options)

add_executable(bench_env bench_env.cpp)
target_link_libraries(bench_env PRIVATE cbtrl::actors cbtrl::env_goal_reach_2d cbtrl::env_warehouse cbtrl::btxml benchmark::benchmark cbtrl::options)
target_compile_definitions(bench_env PRIVATE CBTRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(CBTRL_BUILD_TRANSPORT)
  add_executable(bench_transport bench_transport.cpp bare_dds_pair.cpp)
  target_link_libraries(bench_transport PRIVATE cbtrl::transport cbtrl::idl cbtrl::options)
  target_compile_definitions(bench_transport PRIVATE CBTRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Benchmarks (bench/run.sh drives them; nothing here is a timed test).
find_package(benchmark REQUIRED)

add_executable(kairos-floor floor/kairos_floor.cpp)
target_link_libraries(kairos-floor PRIVATE kairos_dds kairos_warnings kairos_transport_code)

add_executable(kairos-micro-bench micro_bench.cpp)
target_link_libraries(kairos-micro-bench PRIVATE kairos_sim_core kairos_allocation_counter benchmark::benchmark kairos_warnings)
target_compile_definitions(kairos-micro-bench PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")

# kairos_common: scenario, graph, signals, integrators, special functions,
# telemetry and summary writers. No DDS, no process code.
add_library(kairos_common
  src/graph.cpp
  src/signals.cpp
  src/input_model.cpp
  src/scenario.cpp
  src/two_power.cpp
  src/faults.cpp
  src/telemetry.cpp
  src/cost.cpp
  src/deadline.cpp
  src/summary.cpp
  src/files.cpp
  src/background_file.cpp
)
target_include_directories(kairos_common PUBLIC include)
target_link_libraries(kairos_common
  PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads
  PRIVATE kairos_warnings)
target_compile_definitions(kairos_common PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
# Code that runs once per process or per run (see kairos_cold_code): the
# scenario loader, the graph's checks and its design SVDs, the summary.
set_source_files_properties(src/scenario.cpp src/graph.cpp src/summary.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")
add_subdirectory(security)
add_subdirectory(dds)

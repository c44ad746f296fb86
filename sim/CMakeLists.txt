# kairos_sim_core: agent, plant, leader and attacker wired together in one
# process, no DDS: the reference for distributed runs and the fast path for
# sweeps. kairos-sim and kairos-design are its command-line tools.
# kairos_plots: the figures of a run directory (kairos-sim, kairos-launch).
add_library(kairos_plots src/plots.cpp)
target_include_directories(kairos_plots PUBLIC include)
target_link_libraries(kairos_plots PUBLIC kairos_agent_core kairos_common PRIVATE kairos_warnings)
target_compile_definitions(kairos_plots PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")

add_library(kairos_sim_core src/simulation.cpp src/run.cpp src/batch.cpp)
target_include_directories(kairos_sim_core PUBLIC include)
target_link_libraries(kairos_sim_core
  PUBLIC kairos_plots kairos_agent_bus kairos_bus kairos_agent_core kairos_plant kairos_leader kairos_attacker kairos_common Threads::Threads
  PRIVATE kairos_warnings)

add_executable(kairos-sim src/kairos_sim_main.cpp)
# The command line and the run's orchestration; the steps are kairos_sim_core's (-O3).
set_source_files_properties(src/kairos_sim_main.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")
target_link_libraries(kairos-sim PRIVATE kairos_sim_core CLI11::CLI11 kairos_warnings)

add_executable(kairos-design src/kairos_design_main.cpp)
target_link_libraries(kairos-design PRIVATE kairos_sim_core CLI11::CLI11 kairos_warnings kairos_cold_code)

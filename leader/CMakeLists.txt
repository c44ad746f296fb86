add_library(kairos_leader src/leader.cpp)
target_include_directories(kairos_leader PUBLIC include)
target_link_libraries(kairos_leader PUBLIC kairos_common PRIVATE kairos_warnings)

add_executable(kairos-leader src/leader_main.cpp)
set_source_files_properties(src/leader_main.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")  # the command line; the leader's dynamics are kairos_leader's
target_link_libraries(kairos-leader PRIVATE kairos_leader kairos_dds kairos_warnings kairos_transport_code)

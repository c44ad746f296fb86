add_library(kairos_leader src/leader.cpp)
target_include_directories(kairos_leader PUBLIC include)
target_link_libraries(kairos_leader PUBLIC kairos_common PRIVATE kairos_warnings)

add_executable(kairos-leader src/leader_main.cpp)
target_link_libraries(kairos-leader PRIVATE kairos_leader kairos_dds kairos_warnings)

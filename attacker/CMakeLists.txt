add_library(kairos_attacker src/attacker.cpp)
target_include_directories(kairos_attacker PUBLIC include)
target_link_libraries(kairos_attacker PUBLIC kairos_leader kairos_common PRIVATE kairos_warnings)

add_executable(kairos-attacker src/attacker_main.cpp)
target_link_libraries(kairos-attacker PRIVATE kairos_attacker kairos_dds kairos_warnings)

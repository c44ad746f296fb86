add_library(kairos_attacker src/attacker.cpp)
target_include_directories(kairos_attacker PUBLIC include)
target_link_libraries(kairos_attacker PUBLIC kairos_leader kairos_common PRIVATE kairos_warnings)

add_executable(kairos-attacker src/attacker_main.cpp)
set_source_files_properties(src/attacker_main.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")  # the command line; the signals are kairos_attacker's
target_link_libraries(kairos-attacker PRIVATE kairos_attacker kairos_dds kairos_warnings kairos_transport_code)

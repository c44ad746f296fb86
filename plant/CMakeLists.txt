add_library(kairos_plant src/plant.cpp)
target_include_directories(kairos_plant PUBLIC include)
target_link_libraries(kairos_plant PUBLIC kairos_common PRIVATE kairos_warnings)

add_executable(kairos-plant src/plant_main.cpp src/plant_process.cpp)
set_source_files_properties(src/plant_main.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")  # the command line
target_link_libraries(kairos-plant PRIVATE kairos_plant kairos_dds kairos_warnings kairos_transport_code)

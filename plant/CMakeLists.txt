add_library(kairos_plant src/plant.cpp)
target_include_directories(kairos_plant PUBLIC include)
target_link_libraries(kairos_plant PUBLIC kairos_common PRIVATE kairos_warnings)

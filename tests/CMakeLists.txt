find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(kairos_unit_tests
  test_graph.cpp
)
target_link_libraries(kairos_unit_tests PRIVATE kairos_sim_core GTest::gtest_main kairos_warnings)
target_compile_definitions(kairos_unit_tests PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
gtest_discover_tests(kairos_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

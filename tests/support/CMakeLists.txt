# Counts heap allocations (allocation_counter.hpp). An OBJECT library, so that
# its malloc & co. are always linked in and interpose the C allocator.
add_library(kairos_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(kairos_allocation_counter PUBLIC ${KAIROS_SOURCE_DIR}/tests)
target_link_libraries(kairos_allocation_counter PRIVATE kairos_warnings)

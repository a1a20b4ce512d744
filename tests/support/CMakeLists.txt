# Code the subsystems' test binaries share.

# The counting allocator: an object library, so that its replacements of malloc and
# operator new are in every binary that links it, whether or not the test names them.
add_library(divcam_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(divcam_test_allocation_counter PUBLIC ${PROJECT_SOURCE_DIR}/tests)

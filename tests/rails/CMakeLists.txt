divcam_tests(rails DEPS divcam_synth)

# The real frames of the workspace (../shared/data/real beside the checkout); a clone
# elsewhere names them with -DDIVCAM_REAL_DATA_DIR=... and the tests that need them say
# they are skipped when they are not there.
set(DIVCAM_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real" CACHE PATH "folder of the real test frames")
target_compile_definitions(test_rails PRIVATE DIVCAM_REAL_DATA_DIR="${DIVCAM_REAL_DATA_DIR}")

divcam_tests(shm DEPS divcam_shm)

# The C consumer, compiled as C99: proves shm_abi.h and shm/consumer.h are plain C.
add_executable(shm_c_consumer helper/c_consumer.c)
set_target_properties(shm_c_consumer PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_compile_options(shm_c_consumer PRIVATE -pedantic)
target_link_libraries(shm_c_consumer PRIVATE divcam_shm)
set_target_properties(shm_c_consumer PROPERTIES LINKER_LANGUAGE CXX)

# A producer process for the consumers in other languages (Python) and the CLI test.
add_executable(shm_test_producer helper/test_producer.cpp)
set_target_properties(shm_test_producer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_link_libraries(shm_test_producer PRIVATE divcam_shm)

add_dependencies(test_shm shm_c_consumer shm_test_producer divcam-shm)
target_compile_definitions(test_shm PRIVATE SHM_C_CONSUMER="$<TARGET_FILE:shm_c_consumer>")

# `divcam shm-dump` as a consumer: a binary of its own, as it needs the whole tool built.
add_executable(test_shm_dump dump/shm_dump_test.cpp)
set_target_properties(test_shm_dump PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_link_libraries(test_shm_dump PRIVATE divcam_shm nlohmann_json::nlohmann_json
  opencv_imgcodecs GTest::gtest GTest::gtest_main)
target_compile_definitions(test_shm_dump PRIVATE DIVCAM_TOOL="$<TARGET_FILE:divcam-tool>")
add_dependencies(test_shm_dump divcam-tool)
gtest_discover_tests(test_shm_dump DISCOVERY_TIMEOUT 60 PROPERTIES LABELS shm)

# divcam_shm.Reader is the pure-Python reader here; test_shm.py reads through
# libdivcam-shm too, except in the sanitizer build, whose library an uninstrumented python
# cannot load (tests/e2e/consumer_sdk_test.py preloads the runtime for it).
set(python_env "PYTHONPATH=${PROJECT_SOURCE_DIR}/python"
                 "SHM_TEST_PRODUCER=$<TARGET_FILE:shm_test_producer>" "DIVCAM_SHM_BACKEND=python")
if(NOT DIVCAM_SANITIZE)
  list(APPEND python_env "DIVCAM_SHM_LIBRARY=$<TARGET_FILE:divcam-shm>")
endif()
add_test(NAME shm_python_consumer
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/python/tests/test_shm.py -v)
# python3-numpy comes with scripts/install-deps: a missing numpy is a failure, not a skip.
add_test(NAME shm_python_numpy
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/python/tests/test_shm_numpy.py -v)
add_test(NAME shm_python_hostile
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/python/tests/test_shm_hostile.py -v)
add_test(NAME shm_python_header_fuzz
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/python/tests/test_shm_header_fuzz.py -v)
set_tests_properties(shm_python_consumer shm_python_numpy shm_python_hostile shm_python_header_fuzz PROPERTIES
  LABELS shm ENVIRONMENT "${python_env}" TIMEOUT 60)

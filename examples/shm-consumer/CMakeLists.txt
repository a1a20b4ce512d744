# The example consumers against an installed libdivcam-shm:
#   cmake -S examples/shm-consumer -B build-example -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.22)
project(divcam_shm_consumer LANGUAGES C CXX)

find_package(divcam-shm 2 REQUIRED)

add_executable(shm_consumer shm_consumer.c)
target_link_libraries(shm_consumer PRIVATE divcam::shm)

add_executable(shm_consumer_cpp shm_consumer.cpp)
set_target_properties(shm_consumer_cpp PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
target_link_libraries(shm_consumer_cpp PRIVATE divcam::shm)

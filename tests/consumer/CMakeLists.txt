# A user's own project against an installed biax: configured with
# -DCMAKE_PREFIX_PATH=<install prefix>, built and run by the ctest test install.consumer.
cmake_minimum_required(VERSION 3.25)
project(biax_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(biax 0.1 CONFIG REQUIRED)
add_executable(biax_consumer main.cpp)
target_link_libraries(biax_consumer PRIVATE biax::camera biax::tracking biax::synthetic biax::dem biax::biaxial biax::calibrate)

# A program outside flexvi's tree that links the installed library (apps/install_test.sh
# builds it against `cmake --install` into a temporary prefix).
cmake_minimum_required(VERSION 3.22)
project(flexvi_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(flexvi CONFIG REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE flexvi::flexvi)

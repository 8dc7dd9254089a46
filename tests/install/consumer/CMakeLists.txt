# A project of someone else's that uses the installed safeprio package:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(safeprio_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(safeprio 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE safeprio::engine)
target_compile_definitions(consumer PRIVATE SAFEPRIO_PACKAGE_DATA_DIR="${SAFEPRIO_DATA_DIR}")

cmake_minimum_required(VERSION 3.25)
project(safeprio VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Learning safe soft task priorities for whole-body torque controllers")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SAFEPRIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SAFEPRIO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
set(SAFEPRIO_SANITIZE "OFF" CACHE STRING
    "Sanitizers for every target: address,undefined (or ON), thread, OFF (docs/RELIABILITY.md)")
option(SAFEPRIO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(Warnings)
include(Sanitizers)
include(Dependencies)
include(SafeprioTargets)

# Path of the source tree's assets, compiled into tests and the CLI as a default.
set(SAFEPRIO_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# Libraries in dependency order (docs/ARCHITECTURE.md draws the arrows).
foreach(lib optimize control engine reports)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt)
    add_subdirectory(${lib})
  endif()
endforeach()
add_subdirectory(cli)
add_subdirectory(python)
# `cmake --install`, the CMake package find_package(safeprio) and the .deb (CPack).
include(SafeprioInstall)

if(SAFEPRIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

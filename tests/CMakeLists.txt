# Tests mirror the libraries: tests/<library>/ holds <source>_test.cpp files.
# Benchmarks (Google Benchmark) live in tests/bench/.
foreach(dir optimize control engine reports cli bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Tests mirror the libraries: tests/<library>/ holds <source>_test.cpp files.
# Benchmarks (Google Benchmark) live in tests/bench/.
foreach(dir optimize control engine reports cli bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Source-tree checks: include directions and self-contained product files.
add_test(NAME layering.include_directions
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
add_test(NAME layering.self_contained
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_self_contained.cmake)
set_tests_properties(layering.include_directions layering.self_contained PROPERTIES LABELS unit)

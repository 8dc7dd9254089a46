# Tests mirror the libraries: tests/<library>/ holds <source>_test.cpp files.
# Benchmarks (Google Benchmark) live in tests/bench/.
foreach(dir optimize control engine reports cli bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(SAFEPRIO_FUZZ)
  add_subdirectory(fuzz)
endif()

# Source-tree checks: include directions and self-contained product files.
add_test(NAME layering.include_directions
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
add_test(NAME layering.self_contained
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_self_contained.cmake)
set_tests_properties(layering.include_directions layering.self_contained PROPERTIES LABELS unit)

# The installed package (tests/install): the relocated prefix with the source
# tree hidden, a consumer project built against it, the .deb files.
set(SAFEPRIO_INSTALL_TEST ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh)
add_test(NAME install.binary COMMAND bash ${SAFEPRIO_INSTALL_TEST} ${CMAKE_SOURCE_DIR} ${PROJECT_BINARY_DIR} binary)
add_test(NAME install.consumer COMMAND bash ${SAFEPRIO_INSTALL_TEST} ${CMAKE_SOURCE_DIR} ${PROJECT_BINARY_DIR} consumer)
add_test(NAME install.deb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/deb_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install.binary PROPERTIES LABELS integration TIMEOUT 300)
if(SAFEPRIO_HAVE_PYTHON)
  # The installed Python package beside the installed CLI (python/).
  add_test(NAME install.python
           COMMAND bash ${SAFEPRIO_INSTALL_TEST} ${CMAKE_SOURCE_DIR} ${PROJECT_BINARY_DIR} python ${SAFEPRIO_PYTHON_INSTALL_DIR})
  set_tests_properties(install.python PROPERTIES LABELS integration TIMEOUT 300)
endif()
set_tests_properties(install.consumer install.deb PROPERTIES LABELS slow TIMEOUT 900)

# safeprio_add_library(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
#   One library per folder: target safeprio_NAME, alias safeprio::NAME, public
#   headers under <folder>/include/safeprio/<path>/ (engine's concerns are
#   engine_model, engine_sim, ... with headers in safeprio/engine/<concern>/).
function(safeprio_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT ARG_SOURCES)
    message(STATUS "safeprio: library '${name}' has no sources yet; skipped")
    return()
  endif()
  add_library(safeprio_${name} STATIC ${ARG_SOURCES})
  add_library(safeprio::${name} ALIAS safeprio_${name})
  target_include_directories(safeprio_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(safeprio_${name} PUBLIC ${ARG_PUBLIC_DEPS}
                                         PRIVATE $<BUILD_INTERFACE:safeprio::warnings> ${ARG_PRIVATE_DEPS})
  set_target_properties(safeprio_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  # Installed with its headers and exported as safeprio::NAME (cmake/SafeprioInstall.cmake).
  set_property(GLOBAL APPEND PROPERTY SAFEPRIO_INSTALL_TARGETS safeprio_${name})
  set_property(GLOBAL APPEND PROPERTY SAFEPRIO_INSTALL_HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
endfunction()

# safeprio_add_gtest(NAME LIBRARY PREFIX LABEL SOURCES ... LIBS ...)
#   A GoogleTest executable whose tests are discovered as PREFIX.Suite.Case
#   and carry LABEL (unit, integration or slow).
function(safeprio_add_gtest name)
  cmake_parse_arguments(ARG "" "PREFIX;LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE safeprio::warnings ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    SAFEPRIO_SOURCE_DIR="${SAFEPRIO_SOURCE_DIR}"
    SAFEPRIO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} TEST_PREFIX "${ARG_PREFIX}." DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT})
endfunction()

# safeprio_add_benchmark(NAME SOURCES ... LIBS ...): a Google Benchmark program in bin/.
function(safeprio_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT SAFEPRIO_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE safeprio::warnings ${ARG_LIBS} benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(${name} PRIVATE SAFEPRIO_SOURCE_DIR="${SAFEPRIO_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

# safeprio_add_library_tests(LIBRARY LIBS ...)
#   Globs tests/<LIBRARY>/ and its subfolders (tests mirror the sources'
#   folders): *_test.cpp (label unit), *_itest.cpp (integration),
#   *_slowtest.cpp (slow); one executable per label, tests named LIBRARY.Suite.Case.
function(safeprio_add_library_tests lib)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  foreach(kind unit integration slow)
    if(kind STREQUAL unit)
      set(pattern "*_test.cpp")
    elseif(kind STREQUAL integration)
      set(pattern "*_itest.cpp")
    else()
      set(pattern "*_slowtest.cpp")
    endif()
    file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${pattern})
    if(sources)
      safeprio_add_gtest(${lib}_${kind}_tests PREFIX ${lib} LABEL ${kind}
                         SOURCES ${sources} LIBS ${ARG_LIBS})
      target_include_directories(${lib}_${kind}_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
      # Only tests that run the executable wait for it to build.
      if(TARGET safeprio AND NOT kind STREQUAL unit)
        target_compile_definitions(${lib}_${kind}_tests PRIVATE SAFEPRIO_EXE="$<TARGET_FILE:safeprio>")
        add_dependencies(${lib}_${kind}_tests safeprio)
      endif()
    endif()
  endforeach()
endfunction()

# safeprio_add_sanitizer_tests(NAME SOURCES ... LIBS ... [EXE])
#   A GoogleTest executable of a few test files of the suite, built only on
#   request (not part of `all`, no ctest entries: its tests are ctest tests of
#   their suite already). The sanitizer stages of .ci/run and ci/nightly.sh
#   build and run it directly instead of the whole suite (docs/RELIABILITY.md
#   "Sanitizers and fuzzing"). EXE: its tests run the safeprio executable.
function(safeprio_add_sanitizer_tests name)
  cmake_parse_arguments(ARG "EXE" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} EXCLUDE_FROM_ALL ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE safeprio::warnings ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SAFEPRIO_SOURCE_DIR="${SAFEPRIO_SOURCE_DIR}"
    SAFEPRIO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  if(ARG_EXE AND TARGET safeprio)
    target_compile_definitions(${name} PRIVATE SAFEPRIO_EXE="$<TARGET_FILE:safeprio>")
    add_dependencies(${name} safeprio)
  endif()
endfunction()

# The `safeprio` Python package (docs/PYTHON.md): the pybind11 extension
# safeprio._safeprio over the libraries, and the pure-Python package around
# it. Built when pybind11 (Debian pybind11-dev), the Python development files
# and numpy are found for the interpreter Python3_EXECUTABLE (default: the
# system's /usr/bin/python3, which Debian's python3-* packages serve).
#
# Build tree: build/python/safeprio/ is an importable package
# (PYTHONPATH=build/python). Install: <prefix>/${SAFEPRIO_PYTHON_INSTALL_DIR}/safeprio,
# component python (the python3-safeprio .deb).
option(SAFEPRIO_BUILD_PYTHON "Build the Python package (needs pybind11, numpy, the Python headers)" ON)
if(NOT SAFEPRIO_BUILD_PYTHON)
  message(STATUS "safeprio: Python package off (SAFEPRIO_BUILD_PYTHON=OFF)")
  return()
endif()

if(NOT SAFEPRIO_SANITIZE STREQUAL "OFF")
  # A sanitized extension cannot be loaded by an uninstrumented interpreter.
  message(STATUS "safeprio: Python package NOT built: SAFEPRIO_SANITIZE=${SAFEPRIO_SANITIZE}")
  set(SAFEPRIO_HAVE_PYTHON OFF PARENT_SCOPE)
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
# TRUE in `var` when the interpreter imports `module`.
function(safeprio_python_imports module var)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import ${module}" RESULT_VARIABLE status OUTPUT_QUIET ERROR_QUIET)
  if(status EQUAL 0)
    set(${var} TRUE PARENT_SCOPE)
  else()
    set(${var} FALSE PARENT_SCOPE)
  endif()
endfunction()
set(safeprio_python_missing "")
if(NOT Python3_Interpreter_FOUND OR NOT Python3_Development.Module_FOUND)
  set(safeprio_python_missing "the Python 3 headers (Debian python3-dev) for ${Python3_EXECUTABLE}")
else()
  find_package(pybind11 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    set(safeprio_python_missing "pybind11 (Debian pybind11-dev)")
  else()
    safeprio_python_imports(numpy safeprio_have_numpy)
    if(NOT safeprio_have_numpy)
      set(safeprio_python_missing "numpy for ${Python3_EXECUTABLE} (Debian python3-numpy)")
    endif()
  endif()
endif()
if(safeprio_python_missing)
  message(STATUS "safeprio: Python package NOT built: no ${safeprio_python_missing}")
  set(SAFEPRIO_HAVE_PYTHON OFF PARENT_SCOPE)
  return()
endif()
set(SAFEPRIO_HAVE_PYTHON ON PARENT_SCOPE)

# Where the package goes under the prefix: Debian's dist-packages directory
# for its own interpreter, else the interpreter's platlib relative to its prefix.
if(NOT SAFEPRIO_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
      "import sysconfig;print('lib/python3/dist-packages' if 'deb_system' in sysconfig.get_scheme_names() else sysconfig.get_path('platlib', vars={'base': '', 'platbase': ''}).lstrip('/'))"
    OUTPUT_VARIABLE safeprio_python_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(SAFEPRIO_PYTHON_INSTALL_DIR ${safeprio_python_dir} CACHE STRING "Python package directory, relative to the prefix")
endif()
set(SAFEPRIO_PYTHON_INSTALL_DIR ${SAFEPRIO_PYTHON_INSTALL_DIR} PARENT_SCOPE)
# The .deb's interpreter dependency: the extension is built for one minor version.
math(EXPR safeprio_python_next "${Python3_VERSION_MINOR} + 1")
set(SAFEPRIO_PYTHON_DEPENDS
    "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}~), python3 (<< ${Python3_VERSION_MAJOR}.${safeprio_python_next})"
    PARENT_SCOPE)
message(STATUS "safeprio: Python package for ${Python3_EXECUTABLE} (${Python3_VERSION}, pybind11 ${pybind11_VERSION}), "
               "installed into <prefix>/${SAFEPRIO_PYTHON_INSTALL_DIR}")
# From <prefix>/<python dir>/safeprio back to the prefix (the bundled assets).
string(REGEX REPLACE "[^/]+" ".." safeprio_python_up "${SAFEPRIO_PYTHON_INSTALL_DIR}/safeprio")

set(package_dir ${PROJECT_BINARY_DIR}/python/safeprio)
pybind11_add_module(safeprio_python MODULE NO_EXTRAS
  src/module.cpp src/common.cpp src/scenario.cpp src/optimizers.cpp src/runs.cpp)
target_link_libraries(safeprio_python PRIVATE safeprio::warnings safeprio::engine safeprio::reports)
target_include_directories(safeprio_python PRIVATE ${PROJECT_BINARY_DIR}/cli/generated)
target_compile_definitions(safeprio_python PRIVATE SAFEPRIO_PYTHON_TO_PREFIX="${safeprio_python_up}")
set_target_properties(safeprio_python PROPERTIES OUTPUT_NAME _safeprio LIBRARY_OUTPUT_DIRECTORY ${package_dir})

set(safeprio_python_files __init__.py __init__.pyi py.typed)
foreach(f ${safeprio_python_files})
  configure_file(safeprio/${f} ${package_dir}/${f} COPYONLY)
endforeach()

install(TARGETS safeprio_python LIBRARY DESTINATION ${SAFEPRIO_PYTHON_INSTALL_DIR}/safeprio COMPONENT python)
list(TRANSFORM safeprio_python_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/safeprio/)
install(FILES ${safeprio_python_files} DESTINATION ${SAFEPRIO_PYTHON_INSTALL_DIR}/safeprio COMPONENT python)

# The pytest suite (python/tests), one ctest test per file (label
# integration), against the CLI of the same build; the tests marked
# @pytest.mark.slow of every file run as python.slow (label slow).
if(SAFEPRIO_BUILD_TESTS)
  enable_testing()  # this directory comes before the top level's tests/
  safeprio_python_imports(pytest safeprio_have_pytest)
  if(NOT safeprio_have_pytest)
    message(STATUS "safeprio: Python tests NOT registered: no pytest for ${Python3_EXECUTABLE} (Debian python3-pytest)")
    return()
  endif()
  file(GLOB safeprio_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(file ${safeprio_python_tests})
    get_filename_component(stem ${file} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${stem})
    add_test(NAME python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -m "not slow" ${file})
    set_tests_properties(python.${name} PROPERTIES LABELS integration)
    list(APPEND safeprio_python_ctests python.${name})
  endforeach()
  add_test(NAME python.slow
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -m slow ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.slow PROPERTIES LABELS slow)
  set_tests_properties(${safeprio_python_ctests} python.slow PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SAFEPRIO_EXE=$<TARGET_FILE:safeprio>;SAFEPRIO_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()

# The product speaks for itself: no file outside tests/ cites a file that is not
# in the repository (developer-only design notes) or a machine path.
#   cmake -DSOURCE_DIR=<repo> -P check_self_contained.cmake
cmake_minimum_required(VERSION 3.25)
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_self_contained: pass -DSOURCE_DIR=<repository root>")
endif()
file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR} LIST_DIRECTORIES false
     ${SOURCE_DIR}/*.cpp ${SOURCE_DIR}/*.hpp ${SOURCE_DIR}/*.in ${SOURCE_DIR}/*.md ${SOURCE_DIR}/*.yaml
     ${SOURCE_DIR}/*.yml ${SOURCE_DIR}/*.json ${SOURCE_DIR}/*.py ${SOURCE_DIR}/*.sh ${SOURCE_DIR}/*.cmake
     ${SOURCE_DIR}/*.urdf ${SOURCE_DIR}/*.txt ${SOURCE_DIR}/run)
set(errors "")
set(checked 0)
foreach(file ${files})
  # Tests may read developer material (e.g. a real robot beside the repository);
  # build trees and git metadata are not the product.
  if(file MATCHES "^(tests/|build[^/]*/|\\.git/)")
    continue()
  endif()
  math(EXPR checked "${checked} + 1")
  file(STRINGS ${SOURCE_DIR}/${file} hits REGEX "FACTS|shared/(design|paper|real-models)|\\.\\./shared|(^|[^A-Za-z0-9_.~-])/(work|home|root)/")
  foreach(hit IN LISTS hits)
    string(REPLACE ";" "," hit "${hit}")
    string(STRIP "${hit}" hit)
    list(APPEND errors "${file}: ${hit}")
  endforeach()
endforeach()
if(errors)
  list(JOIN errors "\n" text)
  message(FATAL_ERROR "self-contained: these lines cite something outside the repository:\n${text}")
endif()
message(STATUS "self-contained: ${checked} files cite nothing outside the repository")

# Checks the include directions of the source tree (docs/ARCHITECTURE.md):
#   cmake -DSOURCE_DIR=<repo> -P check_layers.cmake
# Fails with one line per offending include. Cheap enough to run as a unit test.
cmake_minimum_required(VERSION 3.25)
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layers: pass -DSOURCE_DIR=<repository root>")
endif()

# What each engine concern may include besides itself (one-way, experiment → model).
set(allowed_model "")
set(allowed_sim "model")
set(allowed_scenario "model;sim")
set(allowed_rollout "model;sim;scenario")
set(allowed_batch "model;sim;scenario;rollout")
set(allowed_experiment "model;sim;scenario;rollout;batch")
# The other libraries (engine may use control and optimize; reports may use the engine).
set(allowed_libs_optimize "optimize")
set(allowed_libs_control "control")
set(allowed_libs_engine "engine;control;optimize")
set(allowed_libs_reports "reports;engine;control;optimize")

set(errors "")
file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR}
     ${SOURCE_DIR}/optimize/*.?pp ${SOURCE_DIR}/control/*.?pp
     ${SOURCE_DIR}/engine/*.?pp ${SOURCE_DIR}/reports/*.?pp)
foreach(file ${files})
  string(REGEX MATCH "^[a-z]+" lib "${file}")
  file(STRINGS ${SOURCE_DIR}/${file} includes REGEX "^[ \t]*#[ \t]*include")
  set(concern "")
  if(lib STREQUAL "engine")
    string(REGEX MATCH "^engine/([a-z]+)/" _ "${file}")
    set(concern "${CMAKE_MATCH_1}")
  endif()
  foreach(line ${includes})
    # Library arrows.
    if(line MATCHES "\"safeprio/([a-z]+)/")
      set(target "${CMAKE_MATCH_1}")
      if(NOT target IN_LIST allowed_libs_${lib})
        list(APPEND errors "${file}: ${lib}/ must not include ${target}/: ${line}")
      endif()
    endif()
    # Engine concerns.
    if(concern AND line MATCHES "\"safeprio/engine/([a-z]+)/")
      set(target "${CMAKE_MATCH_1}")
      if(NOT target STREQUAL concern AND NOT target IN_LIST allowed_${concern})
        list(APPEND errors "${file}: engine/${concern} must not include engine/${target}: ${line}")
      endif()
    endif()
    # Bullet: dynamics and collision only in engine/sim's sources; the model
    # layer uses LinearMath's convex-hull computer (pure geometry) in mesh.cpp.
    if(line MATCHES "<(Bullet[A-Za-z]*|LinearMath)/")
      set(ok FALSE)
      if(file MATCHES "^engine/sim/src/")
        set(ok TRUE)
      elseif(file STREQUAL "engine/model/src/mesh.cpp" AND line MATCHES "LinearMath/btConvexHullComputer.h")
        set(ok TRUE)
      endif()
      if(NOT ok)
        list(APPEND errors "${file}: Bullet is included only by engine/sim/src: ${line}")
      endif()
    endif()
  endforeach()
endforeach()

list(LENGTH files count)
if(errors)
  list(JOIN errors "\n" text)
  message(FATAL_ERROR "layering: ${text}")
endif()
message(STATUS "layering: ${count} files, every include follows the arrows")

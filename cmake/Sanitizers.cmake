# SAFEPRIO_SANITIZE builds everything (libraries, executable, tests) with
# sanitizers (docs/RELIABILITY.md "Sanitizers and fuzzing"):
#   address,undefined  ASan + UBSan (ON means this); any UBSan finding aborts
#   thread             TSan (not combinable with address)
#   OFF / empty        none
# SAFEPRIO_FUZZ=ON (clang only) also instruments for libFuzzer's coverage and
# builds the fuzz targets of tests/fuzz.
set(safeprio_sanitizers "${SAFEPRIO_SANITIZE}")
if(safeprio_sanitizers STREQUAL "ON" OR safeprio_sanitizers STREQUAL "TRUE" OR safeprio_sanitizers STREQUAL "1")
  set(safeprio_sanitizers "address,undefined")
elseif(NOT safeprio_sanitizers OR safeprio_sanitizers STREQUAL "OFF")
  set(safeprio_sanitizers "")
endif()
if(safeprio_sanitizers)
  string(REPLACE "," ";" safeprio_sanitizer_list "${safeprio_sanitizers}")
  foreach(s IN LISTS safeprio_sanitizer_list)
    if(NOT s MATCHES "^(address|undefined|thread|leak)$")
      message(FATAL_ERROR "SAFEPRIO_SANITIZE: unknown sanitizer '${s}' (expected address, undefined, thread, leak)")
    endif()
  endforeach()
  if("thread" IN_LIST safeprio_sanitizer_list AND "address" IN_LIST safeprio_sanitizer_list)
    message(FATAL_ERROR "SAFEPRIO_SANITIZE: thread and address cannot be combined")
  endif()
  add_compile_options(-fsanitize=${safeprio_sanitizers} -fno-omit-frame-pointer)
  if("undefined" IN_LIST safeprio_sanitizer_list)
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  add_link_options(-fsanitize=${safeprio_sanitizers})
  message(STATUS "safeprio: sanitizers ${safeprio_sanitizers}")
endif()

if(SAFEPRIO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SAFEPRIO_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Coverage for libFuzzer in every object; the fuzz targets link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

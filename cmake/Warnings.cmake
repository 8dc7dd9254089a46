# safeprio::warnings — the warning flags every project target links to.
add_library(safeprio_warnings INTERFACE)
add_library(safeprio::warnings ALIAS safeprio_warnings)
target_compile_options(safeprio_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>
  $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wnon-virtual-dtor>)

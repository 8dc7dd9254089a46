# The thin `safeprio` executable: one cmd_<name>.cpp per subcommand, each
# registering itself (see command.hpp), so the glob below is the whole list.

# The commit a build came from, for provenance (regression baselines): read at
# configure time; "unknown" outside a git checkout.
execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${SAFEPRIO_SOURCE_DIR}
                OUTPUT_VARIABLE SAFEPRIO_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE safeprio_git_status ERROR_QUIET)
if(NOT safeprio_git_status EQUAL 0 OR NOT SAFEPRIO_GIT_COMMIT)
  set(SAFEPRIO_GIT_COMMIT unknown)
endif()
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/safeprio/version.hpp @ONLY)
file(GLOB SAFEPRIO_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(safeprio main.cpp assets.cpp options.cpp params.cpp ${SAFEPRIO_CLI_COMMANDS})
target_include_directories(safeprio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                            ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(safeprio PRIVATE safeprio::warnings CLI11::CLI11)
foreach(lib optimize control engine reports)
  if(TARGET safeprio::${lib})
    target_link_libraries(safeprio PRIVATE safeprio::${lib})
  endif()
endforeach()
set_target_properties(safeprio PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

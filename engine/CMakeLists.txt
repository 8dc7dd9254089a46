# safeprio::engine — everything about robots and rollouts, one library per
# concern. The arrows run one way, from experiment down to model:
#
#   experiment ──► batch ──► rollout ──► sim ──► model
#        │                      └──────► scenario ──► model
#        └────────────────────────────► scenario
#
# Each concern is its own target with its own include directory, so a header
# of a layer that is not linked cannot be included; tests/layering checks the
# include directions (and that only sim/ includes Bullet's dynamics and
# collision headers) on the sources themselves.
foreach(concern model sim scenario rollout batch experiment)
  add_subdirectory(${concern})
endforeach()

# The whole engine, for the CLI, the reports and the tests.
add_library(safeprio_engine INTERFACE)
add_library(safeprio::engine ALIAS safeprio_engine)
target_link_libraries(safeprio_engine INTERFACE
  safeprio::engine_model safeprio::engine_sim safeprio::engine_scenario
  safeprio::engine_rollout safeprio::engine_batch safeprio::engine_experiment)
set_target_properties(safeprio_engine PROPERTIES EXPORT_NAME engine)
set_property(GLOBAL APPEND PROPERTY SAFEPRIO_INSTALL_TARGETS safeprio_engine)

# Evaluation at scale (label eval; not in sanitizer builds: they check whole-system runs):
# lockstep runs are reproducible, and scripts/evaluate's GNU parallel batch and its report.
set(_eval ${CMAKE_CURRENT_SOURCE_DIR}/system)
add_test(NAME eval_lockstep_reproducible
         COMMAND ${_eval}/lockstep_reproducible.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
add_test(NAME eval_batch_parallel
         COMMAND ${_eval}/batch_parallel.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(eval_lockstep_reproducible eval_batch_parallel PROPERTIES
                     LABELS system TIMEOUT 600 ENVIRONMENT "ARMLAB_EVAL_NO_BUILD=1")

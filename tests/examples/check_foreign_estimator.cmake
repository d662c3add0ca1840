# cmake -DPROGRAM=<foreign_estimator> -DMAX_PERCENT=<p> -P check_foreign_estimator.cmake
# Runs the example; fails unless it exits 0 and its inverse-depth error with the depth priors is
# at most MAX_PERCENT % of the error without them.
execute_process(COMMAND ${PROGRAM} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "foreign_estimator exited with ${rc}")
endif()
set(_num "([0-9]+)\\.([0-9][0-9])")
set(_re "inverse-depth error \\(relative RMSE\\): ${_num} % without priors, ${_num} % with")
if(NOT out MATCHES "${_re}")
  message(FATAL_ERROR "no inverse-depth error line in the output")
endif()
# The percentages have two decimals: compare them in hundredths (math() is integer-only).
math(EXPR without "${CMAKE_MATCH_1} * 100 + 1${CMAKE_MATCH_2} - 100")
math(EXPR with "${CMAKE_MATCH_3} * 100 + 1${CMAKE_MATCH_4} - 100")
math(EXPR bound "${without} * ${MAX_PERCENT} / 100")
if(with GREATER bound)
  message(FATAL_ERROR
          "inverse-depth error with priors ${with} > ${bound} = ${MAX_PERCENT} % of ${without}"
          " (in 0.01 %)")
endif()
message("inverse-depth error with priors ${with} <= ${bound} = ${MAX_PERCENT} % of ${without}"
        " (in 0.01 %)")

# tests for analysis/ (targets prefixed: sim/ has tests of the same names)
foreach(name contacts coverage packing profiles flow block_average steady_state)
  powderflow_add_test(analysis_${name}_test LABEL unit SOURCES ${name}_test.cpp LIBS powderflow::analysis)
endforeach()

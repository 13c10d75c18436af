# powderflow::analysis depends on powderflow::io only.
add_library(powderflow_analysis STATIC
  contacts/contacts.cpp
  coverage/coverage.cpp
  packing/packing.cpp
  profiles/profiles.cpp
  flow/flow.cpp
  averaging/block_average.cpp
  averaging/steady_state.cpp
  averaging/time_bins.cpp
  averaging/trend.cpp
)
add_library(powderflow::analysis ALIAS powderflow_analysis)
target_include_directories(powderflow_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(powderflow_analysis
  PUBLIC powderflow::io
  PRIVATE OpenMP::OpenMP_CXX)

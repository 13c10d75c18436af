# powderflow::sim depends on powderflow::io only.
add_library(powderflow_sim STATIC
  chute_run.cpp
  contact_history.cpp
  engine.cpp
  neighbor_list.cpp
  space_filling_curve.cpp
  openmp_policy.cpp
  scene_builder.cpp
  steady_state.cpp
  collision.cpp
  contact_law.cpp
  timestep.cpp
  memory_estimate.cpp
)
add_library(powderflow::sim ALIAS powderflow_sim)
target_link_libraries(powderflow_sim
  PUBLIC powderflow::io Eigen3::Eigen OpenMP::OpenMP_CXX)
# Lets GCC turn the contact law's selects and square roots into SIMD code
# (with trapping math on, it keeps every select a branch; with errno, every
# sqrt a possible libm call). Neither changes a computed value: no FP
# exception is ever trapped here and errno is never read.
target_compile_options(powderflow_sim PRIVATE -fno-trapping-math -fno-math-errno)

add_executable(powderflow
  main.cpp
  analysis_plots.cpp
  analysis_summary.cpp
  cmd_analyze.cpp
  cmd_check_scene.cpp
  cmd_export_liggghts.cpp
  cmd_export_vtk.cpp
  cmd_info.cpp
  cmd_merge.cpp
  cmd_render.cpp
  cmd_run.cpp
  cmd_sweep.cpp
  frame_selection.cpp
  initial_state.cpp
  pause_meter.cpp
  stop_signal.cpp
  sweep/report.cpp
  sweep/sweep.cpp
)
target_link_libraries(powderflow PRIVATE powderflow::io)
# viz renders through VTK; its autoinit is set on powderflow_viz (viz/CMakeLists.txt).
target_link_libraries(powderflow PRIVATE powderflow::viz)
target_link_libraries(powderflow PRIVATE powderflow::sim)
target_link_libraries(powderflow PRIVATE powderflow::analysis)

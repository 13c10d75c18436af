# tests for viz/: files are read back with VTK's own readers.
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel CommonExecutionModel IOXML IOXMLParser IOImage)

powderflow_add_test(viz_vtk_export_test LABEL unit SOURCES vtk_export_test.cpp
  LIBS powderflow::viz ${VTK_LIBRARIES})
powderflow_add_test(viz_frame_csv_test LABEL unit SOURCES frame_csv_test.cpp
  LIBS powderflow::viz)
powderflow_add_test(viz_display_test LABEL unit SOURCES display_test.cpp
  LIBS powderflow::viz)
powderflow_add_test(viz_render_test LABEL unit SOURCES render_test.cpp
  LIBS powderflow::viz ${VTK_LIBRARIES})
powderflow_add_test(viz_chart_test LABEL unit SOURCES chart_test.cpp
  LIBS powderflow::viz ${VTK_LIBRARIES})
powderflow_add_test(viz_xdmf_writer_test LABEL unit SOURCES xdmf_writer_test.cpp
  LIBS powderflow::viz hdf5::hdf5 ${VTK_LIBRARIES})
powderflow_add_test(viz_cmd_export_vtk_test LABEL unit SOURCES cmd_export_vtk_test.cpp
  LIBS powderflow::viz ${VTK_LIBRARIES})
powderflow_add_test(viz_cmd_render_test LABEL unit SOURCES cmd_render_test.cpp
  LIBS powderflow::viz ${VTK_LIBRARIES})

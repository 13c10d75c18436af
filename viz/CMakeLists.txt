# powderflow::viz depends on powderflow::io only: VTK files, off-screen
# rendering and charts. VTK stays PRIVATE; users see only plain structs.
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel IOXML IOImage IOExport FiltersCore FiltersSources
  InteractionStyle RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
  ChartsCore ViewsContext2D RenderingContext2D RenderingContextOpenGL2)
find_package(X11 REQUIRED)

add_library(powderflow_viz STATIC
  chart.cpp
  display.cpp
  frame_csv.cpp
  render.cpp
  vtk_export.cpp
  xdmf_writer.cpp
)
add_library(powderflow::viz ALIAS powderflow_viz)
target_include_directories(powderflow_viz PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(powderflow_viz
  PUBLIC powderflow::io
  PRIVATE ${VTK_LIBRARIES} X11::X11)
# Targets linking powderflow::viz render: they need VTK's object factories
# (without them vtkRenderWindow::New() is abstract and nothing renders).
vtk_module_autoinit(TARGETS powderflow_viz MODULES ${VTK_LIBRARIES})

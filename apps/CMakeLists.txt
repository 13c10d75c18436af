add_executable(powderflow
  main.cpp
  cmd_check_scene.cpp
)
target_link_libraries(powderflow PRIVATE powderflow::io)

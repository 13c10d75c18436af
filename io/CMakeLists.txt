add_library(powderflow_io STATIC
  scene.cpp
)
add_library(powderflow::io ALIAS powderflow_io)
target_include_directories(powderflow_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(powderflow_io
  PUBLIC Boost::program_options
  PRIVATE hdf5::hdf5 ZLIB::ZLIB)

add_library(powderflow_io STATIC
  scene.cpp
  liggghts_deck.cpp
  liggghts_dump.cpp
  json.cpp
  hdf5_util.cpp
  h5md_writer.cpp
  h5md_reader.cpp
)
add_library(powderflow::io ALIAS powderflow_io)
target_include_directories(powderflow_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(powderflow_io
  PUBLIC Boost::program_options
  PRIVATE hdf5::hdf5 ZLIB::ZLIB)
# recorded in /h5md/creator of every trajectory
set_source_files_properties(h5md_writer.cpp PROPERTIES
  COMPILE_DEFINITIONS POWDERFLOW_VERSION="${PROJECT_VERSION}")

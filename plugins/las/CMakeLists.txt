hmr_reader_plugin(las SOURCES las_reader.cpp)

hmr_reader_plugin(ply SOURCES ply_reader.cpp)

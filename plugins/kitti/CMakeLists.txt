hmr_reader_plugin(kitti SOURCES kitti_reader.cpp)

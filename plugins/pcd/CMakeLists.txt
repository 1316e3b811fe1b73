hmr_reader_plugin(pcd SOURCES pcd_reader.cpp DEPS hmr::pointcloud)

hmr_reader_plugin(nuscenes SOURCES nuscenes_reader.cpp DEPS nlohmann_json::nlohmann_json)

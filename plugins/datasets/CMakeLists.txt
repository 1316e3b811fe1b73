hmr_reader_plugin(datasets SOURCES dataset_layouts.cpp DEPS nlohmann_json::nlohmann_json)

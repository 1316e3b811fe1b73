#pragma once
// The engine's log. What is worth telling but is no error (a motion clip that does not load
// and is skipped, ...) goes to the spdlog logger named "hmr", never into out-parameters:
//   hmr::logger().warn("skipped a clip: {}", message);
// It writes to stderr as "hmr: warning: message" by default; programs set its level and pattern
// (the GUI can add a sink), and spdlog::get("hmr") finds it.
#include <spdlog/logger.h>

namespace hmr {

// Created on first use (thread-safe); one logger for the whole engine.
spdlog::logger& logger();

}  // namespace hmr

#include "hmr/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <memory>

namespace hmr {

spdlog::logger& logger() {
  static const std::shared_ptr<spdlog::logger> log = [] {
    std::shared_ptr<spdlog::logger> l = spdlog::get("hmr");  // a program may have made its own
    if (l == nullptr) {
      l = spdlog::stderr_color_mt("hmr");
      l->set_pattern("%n: %l: %v");  // "hmr: warning: ..."
    }
    return l;
  }();
  return *log;
}

}  // namespace hmr

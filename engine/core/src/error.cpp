#include "hmr/core/error.h"

#include <fmt/format.h>

namespace hmr {

void check(bool condition, const char* message, const char* file, int line) {
  if (!condition)
    throw InvariantError(fmt::format("internal error at {}:{}: {}", file, line, message));
}

}  // namespace hmr

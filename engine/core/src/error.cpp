#include "hmr/core/error.h"

#include <fmt/format.h>

namespace hmr {

void check(bool condition, const char* message, const char* file, int line) {
  if (!condition)
    throw InvariantError(fmt::format("internal error at {}:{}: {}", file, line, message));
}

OptionCheck& OptionCheck::require(bool ok, std::string_view field, std::string_view rule,
                                  double value) {
  if (!ok && problem_.empty()) problem_ = fmt::format("{} must {} (got {})", field, rule, value);
  return *this;
}

OptionCheck& OptionCheck::require(bool ok, std::string_view field, std::string_view rule,
                                  std::string_view value) {
  if (!ok && problem_.empty()) problem_ = fmt::format("{} must {} (got '{}')", field, rule, value);
  return *this;
}

OptionCheck& OptionCheck::nested(std::string_view field, const std::string& problem) {
  if (!problem.empty() && problem_.empty()) problem_ = fmt::format("{}.{}", field, problem);
  return *this;
}

void requireValid(const std::string& problem, const std::string& what) {
  if (problem.empty()) return;
  throw InputError(what.empty() ? problem : fmt::format("{}: {}", what, problem));
}

}  // namespace hmr

#pragma once
// The project's error policy (one class per kind of failure):
//  - hmr::InputError: a file, field or argument supplied by the user is bad (malformed file,
//    wrong shape, missing key). The message names the file and the field or offset.
//  - hmr::IoError: the operating system refused (cannot open, write or rename).
//  - hmr::InvariantError: a programming invariant does not hold. Thrown, never aborted, so a
//    GUI survives it.
// Solvers do not throw on non-convergence; they return a summary.
#include <stdexcept>
#include <string>
#include <string_view>

namespace hmr {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

class InputError : public Error {
 public:
  using Error::Error;
};

class IoError : public Error {
 public:
  using Error::Error;
};

class InvariantError : public Error {
 public:
  using Error::Error;
};

// Throws InvariantError with `message` and the source location when `condition` is false.
void check(bool condition, const char* message, const char* file = __builtin_FILE(),
           int line = __builtin_LINE());

// Option structs: Check() returns "" when the options are valid, else what is wrong, naming the
// field and its valid range ("keypoint_sigma_m must be > 0 (got -1)"); nested structs prefix
// their member ("fit.keypoint_sigma_m ..."). Messages name option fields, never command-line
// flags (that is the CLI's job). OptionCheck builds such a message:
//   return OptionCheck()
//       .require(rounds >= 1, "rounds", "be >= 1", rounds)
//       .nested("fit", fit.Check())
//       .problem();
class OptionCheck {
 public:
  // Records "<field> must <rule> (got <value>)" unless `ok`; only the first problem is kept.
  OptionCheck& require(bool ok, std::string_view field, std::string_view rule, double value);
  OptionCheck& require(bool ok, std::string_view field, std::string_view rule,
                       std::string_view value);  // (got 'value')
  // Records a nested struct's problem as "<field>.<problem>".
  OptionCheck& nested(std::string_view field, const std::string& problem);
  std::string problem() const { return problem_; }

 private:
  std::string problem_;
};

// Throws InputError("<what>: <problem>") (or just the problem when `what` is empty) when
// `problem` (a Check() result) is not empty.
void requireValid(const std::string& problem, const std::string& what = {});

}  // namespace hmr

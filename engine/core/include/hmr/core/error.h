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

}  // namespace hmr

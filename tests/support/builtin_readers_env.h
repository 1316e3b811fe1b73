#pragma once
// For test programs that read frames through ReaderRegistry::global() (directly, or through
// enumerateFrames and runBatch): registers the built-in readers before the first test runs.
// Include it in the program's test source; the program links hmr_plugins.
#include <gtest/gtest.h>

#include "hmr/plugins/builtin_readers.h"

namespace hmr::test {

class BuiltinReadersEnvironment final : public ::testing::Environment {
 public:
  void SetUp() override { builtinReaders(); }
};

// gtest's way to add an environment without writing main().
inline ::testing::Environment* const kBuiltinReadersEnvironment =
    ::testing::AddGlobalTestEnvironment(new BuiltinReadersEnvironment);

}  // namespace hmr::test

#include "hmr/plugins/builtin_readers.h"

namespace hmr {

ReaderRegistry& builtinReaders() {
  static const bool registered = (registerBuiltinReaders(ReaderRegistry::global()), true);
  (void)registered;
  return ReaderRegistry::global();
}

}  // namespace hmr

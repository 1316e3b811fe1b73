#!/usr/bin/env bash
# The code's format (ctest Style.ClangFormatAndLineLength): every C++ source and header of the
# repository is as .clang-format makes it, and no line is longer than 110 columns. A check only:
# to fix, run  clang-format -i $(git ls-files '*.cpp' '*.h')
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp')
[ "${#files[@]}" -gt 0 ] || { echo "style: no sources listed by git"; exit 1; }
bad=0
if ! clang-format --dry-run --Werror "${files[@]}" 2> /tmp/hmr-style.$$; then
  grep -E "^[^ ].*: (error|warning):" /tmp/hmr-style.$$ | cut -d: -f1 | sort -u | sed 's/^/not formatted: /'
  bad=1
fi
rm -f /tmp/hmr-style.$$
long=$(awk 'length > 110 {print FILENAME ":" FNR ": " length " columns"}' "${files[@]}")
if [ -n "$long" ]; then echo "$long"; bad=1; fi
[ "$bad" = 0 ] && echo "style: ${#files[@]} files formatted, no line over 110 columns"
[ "$bad" = 0 ] || echo "style: run  clang-format -i \$(git ls-files '*.cpp' '*.h')  and break the long lines"
exit "$bad"

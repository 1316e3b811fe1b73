#!/usr/bin/env bash
# Writes docs/cli.md from the programs' own --help, so the reference cannot drift:
#   scripts/cli-doc.sh [BUILD_DIR] > docs/cli.md
# ctest Docs.CliReferenceIsTheProgramsHelp fails when docs/cli.md differs from what this prints.
set -euo pipefail
bin=$(cd "${1:-$(dirname "$0")/../build}" && pwd)/bin
# The usage lines name the executable as run; the reference names it as a user types it.
clean() { sed -E 's#(Usage: )[^ ]*/(hmr-studio|hmr-view|hmr)#\1\2#; s/[[:space:]]+$//'; }
section() {  # title, command...
  local title=$1; shift
  printf '\n## `%s`\n\n```text\n' "$title"
  "$@" --help 2>/dev/null | clean
  printf '```\n'
}
cat <<'HEAD'
# Command-line reference

Generated from the programs' own `--help` by `scripts/cli-doc.sh build > docs/cli.md`; the test
`Docs.CliReferenceIsTheProgramsHelp` fails when this page and the programs differ. How to use the
commands together: the [README](../README.md) and the other pages of this manual.
HEAD
section "hmr" "$bin/hmr"
subcommands=$("$bin/hmr" --help | awk '/^Subcommands:/ {on = 1; next} on && NF {print $1}')
for c in $subcommands; do
  nested=$("$bin/hmr" "$c" --help 2>/dev/null | awk '/^Subcommands:/ {on = 1; next} on && NF {print $1}')
  section "hmr $c" "$bin/hmr" "$c"
  for n in $nested; do section "hmr $c $n" "$bin/hmr" "$c" "$n"; done
done
section "hmr-view" "$bin/hmr-view"
section "hmr-studio" env QT_QPA_PLATFORM=offscreen XDG_RUNTIME_DIR=/tmp "$bin/hmr-studio"

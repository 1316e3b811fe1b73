#!/usr/bin/env bash
# The manual's checks (ctest Docs.*):
#   tests/docs_test.sh cli BUILD_DIR   docs/cli.md is what scripts/cli-doc.sh prints now
#   tests/docs_test.sh links           every screenshots/*.png is shown in README.md or docs/,
#                                      and every file the README and docs/ link or show exists
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
case "${1:-}" in
  cli)
    fresh=$(mktemp)
    trap 'rm -f "$fresh"' EXIT
    "$root/scripts/cli-doc.sh" "$2" > "$fresh"
    if ! diff -u "$root/docs/cli.md" "$fresh"; then
      echo "docs/cli.md differs from the programs' --help: run scripts/cli-doc.sh build > docs/cli.md"
      exit 1
    fi
    echo "docs/cli.md matches the --help of $(grep -c '^## ' "$fresh") commands"
    ;;
  links)
    cd "$root"
    pages=(README.md docs/*.md)
    bad=0
    for png in screenshots/*.png; do
      grep -q "$png" "${pages[@]}" || grep -q "(\.\./$png)" docs/*.md ||
        { echo "$png is in no page (README.md, docs/*.md)"; bad=1; }
    done
    # Markdown links and images to files of the repository: [text](path) and ![alt](path).
    for page in "${pages[@]}"; do
      dir=$(dirname "$page")
      while IFS= read -r target; do
        target=${target%%#*}
        [ -z "$target" ] && continue
        case "$target" in http://*|https://*|mailto:*) continue ;; esac
        [ -e "$dir/$target" ] || { echo "$page links $target, which does not exist"; bad=1; }
      done < <(grep -oE '\]\([^) ]+\)' "$page" | sed -E 's/^\]\((.*)\)$/\1/')
    done
    [ "$bad" = 0 ] && echo "every screenshot is shown and every link of ${#pages[@]} pages resolves"
    exit "$bad"
    ;;
  *) echo "usage: $0 cli BUILD_DIR | links"; exit 2 ;;
esac

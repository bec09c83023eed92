#!/usr/bin/env bash
# Checks every tracked C++ file against .clang-format. With --fix it reformats them in place.
# Writes a JUnit file when GRASPLDM_FORMAT_JUNIT names one (the test run counts it).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
command -v clang-format >/dev/null || { echo "check_format: clang-format is not installed" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp' 2>/dev/null || find src include test bench -name '*.cpp' -o -name '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  echo "check_format: reformatted ${#files[@]} files"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [ -n "${GRASPLDM_FORMAT_JUNIT:-}" ]; then
  mkdir -p "$(dirname "$GRASPLDM_FORMAT_JUNIT")"
  {
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo "<testsuite name=\"format\" tests=\"1\" failures=\"$([ ${#bad[@]} -eq 0 ] && echo 0 || echo 1)\" errors=\"0\">"
    echo '  <testcase classname="format" name="clang_format">'
    if [ ${#bad[@]} -gt 0 ]; then
      echo "    <failure message=\"${#bad[@]} files differ from .clang-format\">${bad[*]}</failure>"
    fi
    echo '  </testcase>'
    echo '</testsuite>'
  } > "$GRASPLDM_FORMAT_JUNIT"
fi
if [ ${#bad[@]} -gt 0 ]; then
  echo "check_format: ${#bad[@]} of ${#files[@]} files differ from .clang-format (bash scripts/check_format.sh --fix):"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "check_format: ${#files[@]} files match .clang-format"

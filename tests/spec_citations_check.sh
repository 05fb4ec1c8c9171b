#!/usr/bin/env bash
# Every test that docs/spec/*.md and docs/architecture.md cite as proof ("Suite.Name") must exist
# as a TEST/TEST_F/TEST_P under tests/, so a renamed or deleted test cannot leave a claim
# unproved without this failing. Registered in CTest as SpecCitesOnlyExistingTests.
#
#   tests/spec_citations_check.sh [SOURCE_DIR]
# shellcheck disable=SC2001,SC2016  # sed on multi-line text; backticks are literal in the patterns
set -euo pipefail
src=$(cd "${1:-$(dirname "$0")/..}" && pwd)
docs=("$src"/docs/spec/*.md "$src/docs/architecture.md")

cited=$(grep -ohE '\b[A-Z][A-Za-z0-9]+\.[A-Z][A-Za-z0-9_]+\b' "${docs[@]}" | LC_ALL=C sort -u)
have=$(grep -rhoE '^(TEST|TEST_F|TEST_P)\([A-Za-z0-9_]+, *[A-Za-z0-9_]+' \
  --include='*.cc' "$src/tests" | sed -E 's/^TEST(_F|_P)?\(//; s/, */./' | LC_ALL=C sort -u)
suites=$(sed 's/\..*//' <<< "$have" | LC_ALL=C sort -u)
missing=$(LC_ALL=C comm -23 <(echo "$cited") <(echo "$have") || true)
# A citation `Suite.*` (in backticks) names a whole suite; it must exist too.
missing_suites=$(grep -ohE '`[A-Z][A-Za-z0-9]+\.\*`' "${docs[@]}" | sed -E 's/^`//; s/\.\*`$//' |
  LC_ALL=C sort -u | LC_ALL=C comm -23 - <(echo "$suites") || true)
if [[ -n "$missing" || -n "$missing_suites" ]]; then
  echo "docs cite tests that do not exist under tests/:"
  [[ -n "$missing" ]] && sed 's/^/  /' <<< "$missing"
  [[ -n "$missing_suites" ]] && sed 's/^/  suite /' <<< "$missing_suites"
  exit 1
fi
echo "spec_citations_check: $(wc -l <<< "$cited") cited tests, all present"

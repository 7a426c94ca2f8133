#!/usr/bin/env bash
# Runs a kind's contract suite on a test component with one planted bug at a time and
# shows that the suite catches every bug: the component without a bug must pass, each
# bug must fail at least one case. Writes the table "bug | caught by" (Markdown) to TABLE
# and prints it. The bugs are the choices of the component's `bug` parameter, as
# `rhr describe` lists them, so a bug added to the fixture is checked here without
# editing this script.
# Usage: planted_bugs.sh RHR RUNNER PLUGIN_DIR COMPONENT KIND TABLE
set -uo pipefail
rhr=$1
runner=$2
dir=$3
component=$4
kind=$5
table=$6
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

run() {  # run BUG OUT: the suite on the component with that bug; its exit status
  "$runner" --path "$dir" --plugin "$component" --kind "$kind" --param "bug=$1" \
    --gtest_brief=1 > "$2" 2>&1
}

# The clean component passes (0) or passes with cases not run (77).
run none "$work/none.log"
status=$?
if [ $status -ne 0 ] && [ $status -ne 77 ]; then
  echo "planted_bugs.sh: $component without a bug fails its suite:" >&2
  cat "$work/none.log" >&2
  exit 1
fi

bugs=$("$rhr" describe "$component" --path "$dir" | sed -n -E 's/^ +bug +.* one of: (.*)$/\1/p')
if [ -z "$bugs" ]; then
  echo "planted_bugs.sh: rhr describe lists no choices of $component's parameter bug" >&2
  exit 1
fi

missed=0
{
  echo "| planted bug in $component | caught by |"
  echo "|---|---|"
} > "$table"
for bug in $bugs; do
  [ "$bug" = none ] && continue
  run "$bug" "$work/$bug.log"
  status=$?
  # "[  FAILED  ] Contract/StoreContract.CaseName/buggy_store, where ..." -> CaseName
  cases=$(grep -E '^\[  FAILED  \] [A-Za-z]+/[A-Za-z]+\.' "$work/$bug.log" |
    sed -E 's/^\[  FAILED  \] [A-Za-z]+\/[A-Za-z]+\.([A-Za-z0-9_]+)\/.*/\1/' | sort -u |
    paste -sd, - | sed 's/,/, /g')
  if [ $status -eq 0 ] || [ $status -eq 77 ] || [ -z "$cases" ]; then
    cases="NOT CAUGHT (exit $status)"
    missed=$((missed + 1))
    tail -20 "$work/$bug.log" >&2
  fi
  echo "| \`$bug\` | $cases |" >> "$table"
done
cat "$table"
if [ $missed -ne 0 ]; then
  echo "planted_bugs.sh: $missed planted bug(s) passed the $kind suite" >&2
  exit 1
fi

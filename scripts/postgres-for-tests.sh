# shellcheck shell=bash
# Sourced by test.sh and bench.sh. `postgres_for_tests BUILD_DIR` leaves RHR_TEST_POSTGRES_URL
# naming a server for the postgres store's tests and benchmark, so that every run executes
# them, as CI's does:
# - a URL the caller exported is used as it is;
# - otherwise a throwaway server (postgres-test-server.sh) is started in a temporary
#   directory, and stopped, the directory removed, when the sourcing shell exits: after
#   success, a failure or Ctrl-C;
# - nothing is started for a build without the postgres plugin (no libpq).
postgres_for_tests() {
  local build=$1
  if [ -n "${RHR_TEST_POSTGRES_URL:-}" ]; then
    echo "postgres tests: the server of RHR_TEST_POSTGRES_URL" >&2
    return 0
  fi
  if ! grep -q '^RHR_WITH_POSTGRES:BOOL=ON$' "$build/CMakeCache.txt" 2>/dev/null; then
    return 0
  fi
  # Globals: the traps run after this function has returned.
  rhr_pg_server=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/postgres-test-server.sh
  rhr_pg_dir=$(mktemp -d "${TMPDIR:-/tmp}/rhr-test-pg.XXXXXX")
  # Bash runs the EXIT trap also when a signal (Ctrl-C, kill) ends it.
  trap '"$rhr_pg_server" stop "$rhr_pg_dir"' EXIT
  RHR_TEST_POSTGRES_URL=$("$rhr_pg_server" start "$rhr_pg_dir")
  export RHR_TEST_POSTGRES_URL
  echo "postgres tests: a throwaway server at $RHR_TEST_POSTGRES_URL, stopped on exit" >&2
}

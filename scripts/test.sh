#!/usr/bin/env bash
# Builds and runs every pathopt test: the C++ suite (GoogleTest via ctest, build in build/cpp),
# then the Python suite (pytest on the installed package), each after scripts/bootstrap.sh.
# Stops at the first failure with a non-zero exit; a suite that runs no test is a failure too.
#
# Usage: scripts/test.sh [--cpp-only | --python-only] [-- PYTEST_ARGS...]
#   --cpp-only      C++ suite only (bootstraps the dependencies but does not install pathopt)
#   --python-only   Python suite only
#   PYTEST_ARGS     passed to pytest after `tests/python -q`, e.g. `-- -k spline -x`
# Environment: PYTHON (default: python); PATHOPT_JOBS build/test parallelism (default: 2).
# The sanitizer build is scripts/test-sanitizers.sh.
set -euo pipefail
# shellcheck source=scripts/env.sh
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

run_cpp=1 run_python=1 pytest_args=()
while (($#)); do
  case "$1" in
    --cpp-only) run_python=0 ;;
    --python-only) run_cpp=0 ;;
    --) shift; pytest_args=("$@"); break ;;
    -h|--help) sed -n '2,/^set -euo/s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "error: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
((run_cpp || run_python)) || { echo "error: --cpp-only and --python-only exclude each other" >&2; exit 2; }
jobs=${PATHOPT_JOBS:-2}
cd "$PATHOPT_ROOT"

# Dependencies first, pathopt itself only before pytest: a broken Python build then still
# leaves the C++ results in the log.
"$PATHOPT_ROOT/scripts/bootstrap.sh" --deps-only
# shellcheck source=scripts/env.sh
source "$PATHOPT_ROOT/scripts/env.sh"   # again: on a fresh machine ccache is there only now

if ((run_cpp)); then
  log "C++: configure and build build/cpp"
  cmake -S . -B build/cpp -G Ninja -DPATHOPT_BUILD_TESTS=ON -DCMAKE_BUILD_TYPE=Release
  cmake --build build/cpp -j "$jobs"
  log "C++: ctest"
  # --no-tests=error: a build that discovered no test fails instead of passing quietly.
  ctest --test-dir build/cpp --output-on-failure --no-tests=error -j "$jobs"
fi

if ((run_python)); then
  "$PATHOPT_ROOT/scripts/bootstrap.sh"
  log "Python: pytest"
  rc=0
  # On PATHOPT_JOBS workers (pytest-xdist): most of the suite's time is interpreters starting for the
  # CLI tests, so two workers halve it on two cores (939 s -> 535 s measured here); every test uses its
  # own tmp_path, so the workers share nothing.
  "$PYTHON" -m pytest tests/python -q -n "$jobs" "${pytest_args[@]}" || rc=$?
  if ((rc == 5)); then
    echo "error: pytest collected no tests (exit 5); that counts as a failure" >&2
  fi
  ((rc == 0)) || exit "$rc"
fi

log "all requested suites passed"

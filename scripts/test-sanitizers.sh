#!/usr/bin/env bash
# The C++ suite under AddressSanitizer and UndefinedBehaviorSanitizer (-DPATHOPT_SANITIZE=ON),
# built in build/asan. Any sanitizer report fails the run. .ci/run runs it after scripts/test.sh.
#
# Usage: scripts/test-sanitizers.sh
# Environment: PYTHON (default: python); PATHOPT_JOBS build/test parallelism (default: 2).
set -euo pipefail
# shellcheck source=scripts/env.sh
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
case "${1:-}" in
  "") ;;
  -h|--help) sed -n '2,/^set -euo/s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
  *) echo "error: unknown argument '$1' (see --help)" >&2; exit 2 ;;
esac
jobs=${PATHOPT_JOBS:-2}
cd "$PATHOPT_ROOT"

"$PATHOPT_ROOT/scripts/bootstrap.sh" --deps-only

log "configure and build build/asan"
# -O1 -g1: quick to compile, line numbers in sanitizer reports.
cmake -S . -B build/asan -G Ninja -DPATHOPT_BUILD_TESTS=ON -DPATHOPT_SANITIZE=ON \
  -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1"
cmake --build build/asan -j "$jobs"

log "ctest under ASan+UBSan"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir build/asan --output-on-failure --no-tests=error -j "$jobs"
log "sanitizer suite passed"

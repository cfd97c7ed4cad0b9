#!/usr/bin/env bash
# Installs pathopt (scripts/bootstrap.sh), then runs `pathopt demo`: the paper's set-1 baselines
# on both presets, from the robot and targets shipped inside the package. Arguments are passed
# to `pathopt demo` unchanged and it runs in the caller's directory.
#
# Usage: scripts/demo.sh [PATHOPT_DEMO_ARGS...]
# Environment: PYTHON (default: python).
set -euo pipefail
# shellcheck source=scripts/env.sh
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

"$PATHOPT_ROOT/scripts/bootstrap.sh" >&2
exec pathopt demo "$@"

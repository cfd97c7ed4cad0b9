#!/usr/bin/env bash
# Installs pathopt (scripts/bootstrap.sh), then runs `pathopt reproduce`: the paper's set-1 case
# study on both presets (tables, figures, report.md beside the paper's printed figures), from the
# robot and targets shipped inside the package, into OUT_DIR (default ./reproduction).
#
# Usage: scripts/demo.sh [OUT_DIR]
# Environment: PYTHON (default: python).
set -euo pipefail
# shellcheck source=scripts/env.sh
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

"$PATHOPT_ROOT/scripts/bootstrap.sh" >&2
out="${1:-reproduction}"
pathopt reproduce --out "$out"
echo "report: $out/report.md"

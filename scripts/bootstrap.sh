#!/usr/bin/env bash
# Installs everything pathopt needs to build, test and run, then installs pathopt itself:
#   1. Debian packages (only those missing; `apt-get update` only when something is missing),
#   2. cmake and ninja from pip when they are not on PATH,
#   3. the build requirements from pyproject.toml's [build-system] table,
#   4. pathopt with its test extra: `pip install --no-build-isolation ".[test]"`. The build
#      directory is build/{wheel_tag} (pyproject.toml), so a re-run rebuilds incrementally.
# Idempotent; safe to run from any directory.
#
# Usage: scripts/bootstrap.sh [--deps-only]
#   --deps-only   steps 1-3 only (enough for the C++ build and its tests)
# Environment: PYTHON (default: python), the interpreter to install into.
set -euo pipefail
# shellcheck source=scripts/env.sh
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

deps_only=0
for arg in "$@"; do
  case "$arg" in
    --deps-only) deps_only=1 ;;
    -h|--help) sed -n '2,/^set -euo/s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "error: unknown argument '$arg' (see --help)" >&2; exit 2 ;;
  esac
done
cd "$PATHOPT_ROOT"

# --- 1. Debian packages --------------------------------------------------------------------
apt_packages=(
  build-essential    # C++17 compiler, make, libc headers
  pkg-config         # finds orocos-kdl.pc
  ccache             # compiler cache: the wheel reuses build/cpp's objects (scripts/env.sh)
  libeigen3-dev      # Eigen 3.4 (header-only)
  liborocos-kdl-dev  # Orocos KDL 1.5.1 (shared library)
  libnlopt-dev       # NLopt 2.7.1 C API (shared library)
  libnlopt-cxx-dev   # NLopt C++ API, CMake target NLopt::nlopt_cxx
  libgtest-dev       # GoogleTest 1.12.1 (never downloaded at configure time)
  liburdfdom-dev     # urdfdom 3.0: the URDF reader (pulls console_bridge)
  libtinyxml2-dev    # TinyXML-2 9: pathopt reads the URDF's XML itself first (file:line errors, xacro)
  libkdl-parser-dev  # kdl_parser 1.14: urdfdom's model -> KDL::Tree (treeFromUrdfModel)
  libfcl-dev         # FCL 0.7: the exact collision check of every path (distance, contacts; pulls libccd, octomap)
  libassimp-dev      # assimp 5.2: the cell's and the URDF's mesh files (STL, OBJ, ...)
  chromium           # headless browser of the test that renders `pathopt view`'s page (tests only)
)
missing=()
for pkg in "${apt_packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)   # same field as `dpkg -s`
  [[ $status == *" ok installed" ]] || missing+=("$pkg")
done
if ((${#missing[@]})); then
  sudo=()
  if ((EUID != 0)); then
    command -v sudo >/dev/null 2>&1 || { echo "error: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
    sudo=(sudo)
  fi
  log "apt: installing ${missing[*]}"
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  log "apt: all ${#apt_packages[@]} packages present"
fi

# --- 2. cmake and ninja --------------------------------------------------------------------
# A pyenv shim can exist for a tool that the active Python lacks, so run it instead of `command -v`.
tools=()
cmake --version >/dev/null 2>&1 || tools+=(cmake)
ninja --version >/dev/null 2>&1 || tools+=(ninja)
if ((${#tools[@]})); then
  log "pip: installing ${tools[*]}"
  "$PYTHON" -m pip install -q "${tools[@]}"
  hash -r   # forget the failed look-ups; pip put the tools in $PATHOPT_PY_SCRIPTS
  for tool in "${tools[@]}"; do
    "$tool" --version >/dev/null 2>&1 || { echo "error: $tool still not runnable after pip install" >&2; exit 1; }
  done
fi
log "cmake $(cmake --version | sed -n '1s/^cmake version //p'), ninja $(ninja --version)"

# --- 3. build requirements -----------------------------------------------------------------
# Read from pyproject.toml so that the pins live in one place (tomllib: Python >= 3.11).
mapfile -t build_reqs < <("$PYTHON" - <<'PY'
import tomllib
with open("pyproject.toml", "rb") as f:
    print("\n".join(tomllib.load(f)["build-system"]["requires"]))
PY
)
log "pip: build requirements ${build_reqs[*]}"
"$PYTHON" -m pip install -q "${build_reqs[@]}"

if ((deps_only)); then
  log "done (--deps-only: pathopt itself not installed)"
  exit 0
fi

# --- 4. pathopt ----------------------------------------------------------------------------
log "pip: installing pathopt[test] from $PATHOPT_ROOT"
"$PYTHON" -m pip install -q --no-build-isolation ".[test]"
log "done: pathopt $("$PYTHON" -c 'from importlib.metadata import version; print(version("pathopt"))')"

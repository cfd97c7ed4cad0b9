# Sourced by the other scripts in scripts/: repository root, interpreter, PATH and logging.
# It does not change directory; each script decides where it runs.
# shellcheck shell=bash

# shellcheck disable=SC2034  # used by the scripts that source this file
PATHOPT_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

# The Python that builds, installs and tests pathopt (pyenv's on the project machines).
PYTHON=${PYTHON:-python}
if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "error: Python interpreter '$PYTHON' not found; set PYTHON=/path/to/python" >&2
  exit 1
fi

# Console scripts that pip installs (cmake, ninja, pathopt, pytest) come first on PATH, so
# they are found even where no pyenv shim has been made for them yet.
PATHOPT_PY_SCRIPTS=$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_path("scripts"))')
case ":$PATH:" in
  *":$PATHOPT_PY_SCRIPTS:"*) ;;
  *) PATH="$PATHOPT_PY_SCRIPTS:$PATH" ;;
esac
export PATH

export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 PIP_ROOT_USER_ACTION=ignore

log() { printf '[%s] %s\n' "$(basename "$0" .sh)" "$*"; }

# Every C++ build (build/cpp, the wheel's, the sanitizers') goes through ccache when it is there
# (scripts/bootstrap.sh installs it): the wheel then reuses the library objects build/cpp compiled
# (same Release flags), and an unchanged file is not compiled again on the next run. A build cache
# only: what is compiled, and so what is tested, is the same with or without it.
if [[ -z ${CMAKE_CXX_COMPILER_LAUNCHER:-} ]] && command -v ccache >/dev/null 2>&1; then
  export CMAKE_CXX_COMPILER_LAUNCHER=ccache CMAKE_C_COMPILER_LAUNCHER=ccache
  # paths below the checkout hashed relative to it: a fresh clone elsewhere hits the same entries
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PATHOPT_ROOT} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
fi

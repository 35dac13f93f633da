#!/usr/bin/env bash
# Install rSim (PyPI rc-robosim 1.2, Python module `robosim`) into a venv, for
# coach-host/bench/rsim_speed.py.  Idempotent: a venv that already imports robosim 1.2
# is left as it is.
#
#   bash coach-host/bench/install-rsim.sh [VENV]     # default: target/rsim-venv
#   PYTHON=python3.11 bash coach-host/bench/install-rsim.sh   # choose the interpreter
#
# Prints the venv's python path as its last line.
#
# rc-robosim 1.2 ships wheels for CPython 3.6-3.10 only. This script always builds it
# from the sdist (same C++ build on every machine, whatever the Python): that needs
# ODE 0.16.2 (Debian's libode-dev is 0.16.2, double precision, with libccd, as the
# upstream wheels use) and g++, installed with apt-get when missing. The sdist's
# CMakeLists downloads pybind11 2.6.2 from GitHub (unreachable here, and too old for
# Python 3.11): FETCHCONTENT_TRY_FIND_PACKAGE_MODE=ALWAYS makes CMake use the pybind11
# from PyPI installed in the venv instead. The build tools (scikit-build, cmake, ninja)
# come from PyPI in pip's isolated build environment, pinned below. Only package
# registries are used. Takes about half a minute (plus apt and downloads).
set -euo pipefail

VENV=${1:-target/rsim-venv}
PY=${PYTHON:-python3}
RSIM_VERSION=1.2
PYBIND11_VERSION=2.13.6

log() { echo "install-rsim: $*" >&2; }

venv_ok() {
    [ -x "$VENV/bin/python" ] && "$VENV/bin/python" - "$RSIM_VERSION" <<'EOF' 2>/dev/null
import sys
from importlib.metadata import version
import robosim
robosim.VSS(0, 3, 3, 16, [0.0, 0.0, 0.0, 0.0], [[-0.2, 0.0, 0.0], [-0.4, 0.0, 0.0], [-0.6, 0.0, 0.0]],
            [[0.2, 0.0, 0.0], [0.4, 0.0, 0.0], [0.6, 0.0, 0.0]]).step([[1.0, 1.0]] * 6)
sys.exit(0 if version("rc-robosim") == sys.argv[1] else 1)
EOF
}

print_python() {
    (cd "$VENV/bin" && echo "$(pwd -P)/python")
}

if venv_ok; then
    log "rc-robosim $RSIM_VERSION already installed in $VENV"
    print_python
    exit 0
fi

# --- Debian packages, only those missing -------------------------------------------
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

need=()
have_pkg libode-dev || need+=(libode-dev)
command -v g++ >/dev/null 2>&1 || need+=(g++)
if ! command -v "$PY" >/dev/null 2>&1; then
    need+=(python3 python3-venv python3-dev)
else
    # Debian's own python3 needs python3-venv for `-m venv` and python3-dev for Python.h.
    "$PY" -c 'import ensurepip, venv' >/dev/null 2>&1 || need+=(python3-venv)
    "$PY" -c 'import os, sysconfig, sys; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
        >/dev/null 2>&1 || need+=(python3-dev)
fi

if [ ${#need[@]} -gt 0 ]; then
    command -v apt-get >/dev/null 2>&1 || { log "missing ${need[*]} and no apt-get: install them by hand"; exit 1; }
    SUDO=
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null 2>&1 || { log "missing ${need[*]}: run as root (or with sudo)"; exit 1; }
        SUDO=sudo
    fi
    log "apt-get install ${need[*]}"
    $SUDO apt-get update -q
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q "${need[@]}"
fi

# --- the venv -------------------------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
    log "creating venv $VENV with $(command -v "$PY")"
    mkdir -p "$(dirname "$VENV")"
    "$PY" -m venv "$VENV"
fi

# Pins for reproducibility; PIP_CONSTRAINT also reaches pip's isolated build environment.
constraints=$(mktemp)
trap 'rm -f "$constraints"' EXIT
cat >"$constraints" <<EOF
rc-robosim==$RSIM_VERSION
pybind11==$PYBIND11_VERSION
scikit-build==1.0.0
scikit-build-core==1.2.0
cmake==4.5.1
ninja==1.13.2
setuptools==84.2.1
setuptools_scm==10.3.4
wheel==0.48.0
EOF
export PIP_CONSTRAINT="$constraints"
export PIP_DISABLE_PIP_VERSION_CHECK=1

log "installing pybind11 $PYBIND11_VERSION"
"$VENV/bin/python" -m pip install -q "pybind11==$PYBIND11_VERSION"
PYBIND11_DIR=$("$VENV/bin/python" -m pybind11 --cmakedir)

log "building rc-robosim $RSIM_VERSION from its sdist"
cmake_args="-DFETCHCONTENT_TRY_FIND_PACKAGE_MODE=ALWAYS -Dpybind11_DIR=$PYBIND11_DIR -DCMAKE_BUILD_TYPE=Release"
CMAKE_ARGS="$cmake_args" SKBUILD_CONFIGURE_OPTIONS="$cmake_args" \
    "$VENV/bin/python" -m pip install -q --no-binary rc-robosim "rc-robosim==$RSIM_VERSION"

if ! venv_ok; then
    log "rc-robosim installed but 'import robosim' fails in $VENV"
    exit 1
fi
log "done"
print_python

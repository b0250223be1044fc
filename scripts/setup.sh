#!/usr/bin/env bash
# Set up the tipover workspace from nothing but Python 3.11 and the package registries:
#   1. Debian's cmake, g++, make, the Python headers and chromium (for the operator view's
#      browser tests: tests/integration/test_view.py) (apt, only if missing);
#   2. .venv with the pinned wheels of requirements.txt / requirements-lock.txt, then the
#      CMake path fix for the ROS wheels (scripts/fix_cmake_paths.py);
#   3. the tf2_msgs shim (ros2_ws/shims/tf2_msgs, TFMessage only) into ros2_ws/shims/install,
#      only when no tf2_msgs is importable (a full ROS install keeps its own);
#   4. a colcon build of ros2_ws into ros2_ws/{build,install,log}.
# Each step is skipped when a stamp file says its inputs are unchanged, so a re-run is a
# fast no-op. Afterwards `source scripts/env.sh` gives the environment to run things in.
# Environment: TIPOVER_PYTHON picks the interpreter (default: python3.11, else python3).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
WS="$ROOT/ros2_ws"
VENV_STAMP="$VENV/.tipover-setup-stamp"
BUILD_STAMP="$WS/install/.tipover-setup-stamp"
SHIMS="$WS/shims"
SHIMS_STAMP="$SHIMS/install/.tipover-setup-stamp"

log() { printf 'setup: %s\n' "$*" >&2; }
die() { log "error: $*"; exit 1; }

is_python311() { "$1" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; }

find_python() {
    local candidate
    for candidate in ${TIPOVER_PYTHON:-} python3.11 python3; do
        if command -v "$candidate" >/dev/null && is_python311 "$candidate"; then
            command -v "$candidate"
            return
        fi
    done
    die "Python 3.11 not found (set TIPOVER_PYTHON to its path)"
}

# Debian package names of the build tools that are missing for interpreter $1.
missing_system_packages() {
    local python="$1" missing=()
    command -v cmake >/dev/null || missing+=(cmake)
    command -v g++ >/dev/null || missing+=(g++)
    command -v make >/dev/null || missing+=(make)
    "$python" -c 'import os, sys, sysconfig
sys.exit(not os.path.isfile(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
        || missing+=(python3-dev)
    "$python" -c 'import ensurepip, venv' 2>/dev/null || missing+=(python3-venv)
    # The browser tests drive it over the DevTools protocol on a pipe: no chromium-driver.
    command -v chromium >/dev/null || missing+=(chromium)
    echo "${missing[@]}"
}

install_system_packages() {
    local packages=("$@") sudo=()
    if [[ $(id -u) -ne 0 ]]; then
        command -v sudo >/dev/null || die "need root or sudo to apt-get install ${packages[*]}"
        sudo=(sudo)
    fi
    log "apt-get install ${packages[*]}"
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        "${packages[@]}"
}

# pip install into .venv, without the warnings about this machine's absent local mirrors.
pip_install() {
    "$VENV/bin/python" -m pip install --quiet --no-input --disable-pip-version-check "$@" \
        2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
}

# Hash of the venv's inputs.
venv_key() {
    {
        cat "$ROOT/requirements.txt" "$ROOT/requirements-lock.txt" \
            "$ROOT/scripts/setup.sh" "$ROOT/scripts/fix_cmake_paths.py"
    } | sha256sum | cut -d' ' -f1
}

# Package source files, one path per line.
source_files() {
    (cd "$WS" && find src -type f ! -path '*/__pycache__/*' ! -name '*.pyc' | LC_ALL=C sort)
}

# Hash of the set of source file names.
source_names_key() { source_files | sha256sum | cut -d' ' -f1; }

# Hash of the source files' contents (names included).
source_contents_key() {
    (cd "$WS" && source_files | tr '\n' '\0' | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1
}

setup_venv() {
    local python="$1" key
    # A venv cannot move: its scripts' shebangs name the path it was created at.
    if [[ -e "$VENV" ]] && ! { is_python311 "$VENV/bin/python" \
        && [[ "$(head -n1 "$VENV/bin/pip" 2>/dev/null)" == "#!$VENV/bin/python"* ]]; }; then
        log "removing $VENV (not a working Python 3.11 venv of this checkout)"
        rm -rf "$VENV"
    fi
    key="$(venv_key)"
    if [[ -f "$VENV_STAMP" && "$(cat "$VENV_STAMP")" == "$key" ]]; then
        return
    fi
    if [[ ! -x "$VENV/bin/python" ]]; then
        log "creating $VENV with $python"
        "$python" -m venv "$VENV"
    fi
    log "installing pinned Python packages (requirements.txt, requirements-lock.txt)"
    pip_install -r "$ROOT/requirements.txt" -c "$ROOT/requirements-lock.txt"
    "$VENV/bin/python" "$ROOT/scripts/fix_cmake_paths.py"
    # A changed venv invalidates everything CMake cached about it.
    rm -rf "$WS/build" "$WS/install" "$WS/log"
    echo "$key" >"$VENV_STAMP"
}

# The interface the state publisher's /tf and /tf_static need; the PyPI wheels lack it.
# Its own colcon workspace (ros2_ws/shims, which COLCON_IGNORE hides from the main build), so
# that a full ROS install's tf2_msgs is used instead and the main build never sees two.
build_shims() {
    local key
    # importable from anywhere but this shim (e.g. a sourced /opt/ros/jazzy): use that one
    if "$VENV/bin/python" -c 'import os, sys, tf2_msgs.msg
sys.exit(os.path.realpath(tf2_msgs.__file__).startswith(os.path.realpath(sys.argv[1])))' \
        "$SHIMS/install" 2>/dev/null; then
        log "tf2_msgs is installed: not building the shim"
        rm -rf "$SHIMS/build" "$SHIMS/install" "$SHIMS/log"
        return
    fi
    key="$( (venv_key; echo "$ROOT"; cd "$SHIMS" && find tf2_msgs -type f | LC_ALL=C sort \
        | xargs sha256sum) | sha256sum | cut -d' ' -f1)"
    if [[ -f "$SHIMS_STAMP" && "$(cat "$SHIMS_STAMP")" == "$key" ]]; then
        return
    fi
    log "colcon build of the tf2_msgs shim"
    rm -rf "$SHIMS/build" "$SHIMS/install"
    (
        unset COLCON_PREFIX_PATH CMAKE_PREFIX_PATH PYTHONPATH
        export AMENT_PREFIX_PATH="$VENV"
        export PATH="$VENV/bin:$PATH" VIRTUAL_ENV="$VENV"
        cd "$SHIMS"
        colcon build --base-paths tf2_msgs --build-base build --install-base install \
            --event-handlers status- --cmake-args -DBUILD_TESTING=OFF \
            "-DPython3_EXECUTABLE=$VENV/bin/python"
    ) || die "colcon build of the tf2_msgs shim failed (logs in $SHIMS/log/latest_build)"
    echo "$key" >"$SHIMS_STAMP"
}

# The build stamp holds three hashes: the environment (venv inputs and the checkout's path,
# which CMake caches), the set of source file names, and the source contents.
build_workspace() {
    local env names contents configure=()
    env="$( (venv_key; echo "$ROOT") | sha256sum | cut -d' ' -f1)"
    names="$(source_names_key)"
    contents="$(source_contents_key)"
    if [[ -f "$WS/install/setup.bash" && -f "$BUILD_STAMP" ]]; then
        local old_env old_names old_contents
        read -r old_env old_names old_contents <"$BUILD_STAMP"
        if [[ "$old_env" != "$env" ]]; then
            log "environment or checkout path changed: clean rebuild"
            rm -rf "$WS/build" "$WS/install"
        elif [[ "$old_names" != "$names" ]]; then
            # colcon never removes an installed file whose source is gone, and CMake globs
            # are evaluated at configure time: reinstall everything from a fresh configure.
            log "package files added or removed: reinstalling"
            rm -rf "$WS/install"
            configure=(--cmake-force-configure)
        elif [[ "$old_contents" == "$contents" ]]; then
            return
        fi
    fi
    log "colcon build of $WS"
    (
        # The build sees the venv only, never an overlay sourced by the caller.
        unset COLCON_PREFIX_PATH CMAKE_PREFIX_PATH PYTHONPATH
        export AMENT_PREFIX_PATH="$VENV"
        export PATH="$VENV/bin:$PATH" VIRTUAL_ENV="$VENV"
        cd "$WS"
        colcon build --build-base build --install-base install --event-handlers status- \
            "${configure[@]}" --cmake-args -DBUILD_TESTING=OFF \
            "-DPython3_EXECUTABLE=$VENV/bin/python"
    ) || die "colcon build failed (logs in $WS/log/latest_build)"
    echo "$env $names $contents" >"$BUILD_STAMP"
}

main() {
    local python missing
    python="$(find_python)"
    missing="$(missing_system_packages "$python")"
    if [[ -n "$missing" ]]; then
        # shellcheck disable=SC2086  # word splitting intended: a list of package names
        install_system_packages $missing
        missing="$(missing_system_packages "$python")"
        [[ -z "$missing" ]] || die "still missing after apt-get: $missing"
    fi
    setup_venv "$python"
    build_shims
    build_workspace
}

main "$@"

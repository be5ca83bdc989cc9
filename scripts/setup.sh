#!/usr/bin/env bash
# Set up act_interface from nothing, idempotently:
#   1. a project-local venv (.venv) with every pinned dependency of requirements.txt,
#   2. the CMake path fix for the ROS 2 wheels (scripts/fix_ros_cmake_paths.py),
#   3. colcon build of act_interface_msgs (msg_defs/), act_interface and the MoveIt configuration
#      packages (moveit/*_moveit_config) into build/ and install/,
#   4. the browser of the page's tests (actctl view): Debian's chromium, with apt when missing
#      (Playwright drives it; no browser is ever downloaded by Playwright).
# Each step is skipped when its inputs have not changed since it last succeeded.
set -euo pipefail
cd "$(dirname "$0")/.."
top=$(pwd)
venv="$top/.venv"

pick_python() {
  for py in "${PYTHON:-}" python3.11 python3; do
    [ -n "$py" ] || continue
    if command -v "$py" >/dev/null 2>&1 &&
       "$py" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null; then
      echo "$py"; return 0
    fi
  done
  echo "setup: Python 3.11 is required (the ROS 2 Jazzy wheels are built for cp311); set PYTHON=" >&2
  return 1
}

t0=$(date +%s)
if [ ! -x "$venv/bin/python" ]; then
  py=$(pick_python)
  echo "setup: creating $venv with $py"
  "$py" -m venv "$venv"
fi

deps_hash=$(cat requirements.txt scripts/fix_ros_cmake_paths.py | sha256sum | cut -d' ' -f1)
if [ "$(cat "$venv/.deps-ok" 2>/dev/null)" != "$deps_hash" ]; then
  echo "setup: installing requirements.txt into $venv"
  "$venv/bin/python" -m pip install --disable-pip-version-check -q -r requirements.txt
  "$venv/bin/python" scripts/fix_ros_cmake_paths.py "$venv"
  echo "$deps_hash" > "$venv/.deps-ok"
else
  echo "setup: dependencies up to date"
fi

# Vendored interface packages (vendor_msgs/SOURCES.md): built only when the environment lacks
# them, so they never shadow a real tf2_msgs / control_msgs (a full Jazzy install has both).
vendor_paths=()
for pkg_dir in vendor_msgs/*/; do
  pkg=$(basename "$pkg_dir")
  if [ -e "$venv/share/ament_index/resource_index/packages/$pkg" ]; then
    echo "setup: $pkg comes from the environment (the vendored subset is not built)"
    rm -rf "install/$pkg" "build/$pkg"
  else
    vendor_paths+=("${pkg_dir%/}")
  fi
done

# Inputs of the colcon build: the interface packages and the ament_python metadata.
build_hash=$( (echo "$deps_hash ${vendor_paths[*]}"; find msg_defs vendor_msgs moveit package.xml setup.py setup.cfg resource -type f -not -name '*.pyc' | LC_ALL=C sort | xargs sha256sum) | sha256sum | cut -d' ' -f1)
mkdir -p log
if [ "$(cat install/.build-ok 2>/dev/null)" != "$build_hash" ] ||
   [ ! -f install/act_interface_msgs/share/act_interface_msgs/package.xml ] ||
   [ ! -f install/articulated_6axis_moveit_config/share/articulated_6axis_moveit_config/package.xml ] ||
   { [ ${#vendor_paths[@]} -gt 0 ] && [ ! -d "install/$(basename "${vendor_paths[0]}")" ]; }; then
  echo "setup: colcon build (act_interface_msgs, act_interface, moveit/*_moveit_config${vendor_paths[*]:+, vendored: ${vendor_paths[*]##*/}})"
  (
    # shellcheck disable=SC1091
    source "$venv/bin/activate"
    # The wheels live in the venv prefix: CMake packages and the ament index both.
    export CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv"
    colcon build --base-paths . msg_defs moveit "${vendor_paths[@]}" --symlink-install \
      --event-handlers console_cohesion- status- \
      --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python"
  ) > "$top/log/setup-build.log" 2>&1 || {
    mkdir -p log; tail -n 60 log/setup-build.log >&2
    echo "setup: colcon build failed; full log in log/setup-build.log" >&2
    exit 1
  }
  echo "$build_hash" > install/.build-ok
else
  echo "setup: build up to date"
fi
# The page's browser tests (test/test_view*.py) and `make bench` drive a real headless
# Chromium through Playwright: the distribution's package, never a download of Playwright's.
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
  echo "setup: chromium present"
elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing chromium with apt (the browser of the page's tests)"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get update -qq && apt-get install -y -qq chromium; } \
    > "$top/log/setup-chromium.log" 2>&1 || {
    tail -n 20 "$top/log/setup-chromium.log" >&2
    echo "setup: apt-get install chromium failed; full log in log/setup-chromium.log" >&2
    exit 1
  }
else
  echo "setup: chromium is missing and cannot be installed here (not root, or no apt):" \
       "install it (Debian/Ubuntu: apt-get install chromium) for the page's browser tests" >&2
fi
echo "setup: done in $(( $(date +%s) - t0 )) s"

# Source this file (bash) to get the project environment: the venv, the built interfaces,
# the source tree on PYTHONPATH, and DDS kept on loopback.
_act_top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_act_top/.venv/bin/activate"
# shellcheck disable=SC1091
source "$_act_top/install/local_setup.bash"
export PYTHONPATH="$_act_top${PYTHONPATH:+:$PYTHONPATH}"
# The console scripts act_node and actctl (as `ros2 run act_interface ...` would find them).
export PATH="$_act_top/install/act_interface/lib/act_interface:$PATH"
# This machine may send nothing off loopback: DDS discovery stays on localhost.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset _act_top

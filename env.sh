# Source this file (bash) to get the rhothetaphi workspace in your shell:
#     source env.sh
# - With a ROS 2 Jazzy install already sourced (ROS_DISTRO=jazzy): uses it, plus .venv for the
#   Python tools (rosbags, matplotlib, pytest, pin).
# - Without: activates .venv, where `make setup` installed ROS 2 Jazzy from the PyPI wheels, and
#   points AMENT_PREFIX_PATH / CMAKE_PREFIX_PATH at it so colcon and rclpy find the packages.
# Then sources install/setup.bash (skip with RHOTHETAPHI_SKIP_INSTALL=1, as the build does).
# DDS discovery stays on this machine unless you already chose otherwise.

_rtp_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"

if [ ! -x "$_rtp_root/.venv/bin/python" ]; then
  echo "rhothetaphi: no .venv yet; run 'make setup' (or 'make test') in $_rtp_root first" >&2
  unset _rtp_root
  return 1 2>/dev/null || exit 1
fi

# shellcheck disable=SC1091
source "$_rtp_root/.venv/bin/activate"

if [ "${ROS_DISTRO:-}" != "jazzy" ]; then
  # ROS 2 from the wheels: the venv is the underlay.
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
  esac
  case ":${CMAKE_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;;
  esac
fi

export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"

if [ -z "${RHOTHETAPHI_SKIP_INSTALL:-}" ]; then
  if [ -f "$_rtp_root/install/setup.bash" ]; then
    # shellcheck disable=SC1091
    source "$_rtp_root/install/setup.bash"
  else
    echo "rhothetaphi: workspace not built yet; run 'make build'" >&2
  fi
fi

# tools/ on PATH: `rtp_run PACKAGE EXECUTABLE [ARGS...]`, what `ros2 run` does where the ros2
# CLI is missing.
case ":$PATH:" in
  *":$_rtp_root/tools:"*) ;;
  *) export PATH="$_rtp_root/tools:$PATH" ;;
esac
unset _rtp_root

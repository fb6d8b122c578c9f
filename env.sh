# Source this for an interactive shell with the venv and the ROS variables of the generated
# messages set:   source env.sh
# Not needed for `make` targets or for .venv/bin/hoist-estimator, which work without it.
_hoist_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -x "$_hoist_root/.venv/bin/python" ]; then
  echo "env.sh: run 'make setup' in $_hoist_root first" >&2
else
  # shellcheck disable=SC1091
  source "$_hoist_root/.venv/bin/activate"
  export AMENT_PREFIX_PATH="$_hoist_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export LD_LIBRARY_PATH="$_hoist_root/.venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
fi
unset _hoist_root

#!/usr/bin/env bash
# Run a command inside the project environment:
#   the venv (.venv, which is also the ament prefix of the ROS 2 Jazzy wheels)
#   + the colcon overlay install/setup.bash (if it has been built)
#   + install/quad_gait_planner/lib/quad_gait_planner on PATH (console scripts).
# Usage: scripts/with_env.sh CMD [ARGS...]
set -eo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${QGP_VENV:-$ROOT/.venv}"

if [ "$#" -eq 0 ]; then
  echo "usage: $0 CMD [ARGS...]" >&2
  exit 2
fi
if [ ! -x "$VENV/bin/python" ]; then
  echo "with_env.sh: no venv at $VENV (run 'make venv')" >&2
  exit 1
fi

# activate and colcon's setup scripts read unset variables (COLCON_TRACE,
# AMENT_TRACE_SETUP_FILES, PS1, ...): never source them under 'set -u'.
set +u
# shellcheck disable=SC1091
source "$VENV/bin/activate"
case ":${AMENT_PREFIX_PATH:-}:" in *":$VENV:"*) ;; *) export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$VENV:"*) ;; *) export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
if [ -f "$ROOT/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$ROOT/install/setup.bash"
fi
export PATH="$ROOT/install/quad_gait_planner/lib/quad_gait_planner:$PATH"

exec "$@"

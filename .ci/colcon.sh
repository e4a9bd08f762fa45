#!/usr/bin/env bash
# A colcon workspace from the PyPI wheels, as docs/ros.md ("colcon") tells a ROS user:
# both packages built with stock colcon (no hand-written CMake arguments), `colcon test` +
# `colcon test-result --verbose`, then the INSTALLED nodes run once (goal in, typed explanation out).
#   bash .ci/colcon.sh [VENV]   # VENV: a venv with requirements.txt installed; default: a new one
# Called by .ci/run; exits non-zero on any failure.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
start=$(date +%s)
work=$(mktemp -d "${TMPDIR:-/tmp}/explainable_nav-colcon.XXXXXX")
trap 'rm -rf "$work"' EXIT

VENV=${1:-}
if [ -z "$VENV" ]; then
  VENV="$work/venv"
  "${PYTHON:-python3.11}" -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip
fi
VENV=$(cd "$VENV" && pwd)
# --- the recipe: what to pip install, which variables, which colcon line ---
"$VENV/bin/python" -m pip install -q -r "$repo/requirements.txt" -r "$repo/requirements-test.txt" \
  -r "$repo/requirements-colcon.txt"
set +u; source "$VENV/bin/activate"; set -u
export AMENT_PREFIX_PATH="$VIRTUAL_ENV" CMAKE_PREFIX_PATH="$VIRTUAL_ENV"

# The workspace: a copy of the clone's files (tracked and untracked, not the ignored ones).
ws="$work/ws"
mkdir -p "$ws/src/explainable_nav"
git -C "$repo" ls-files -z --cached --others --exclude-standard \
  | (cd "$repo" && tar --null -T - -cf -) | tar -C "$ws/src/explainable_nav" -xf -
cd "$ws"
# msg_defs is a package inside the package's folder, where colcon's search stops: name both.
PKGS=(--paths src/explainable_nav src/explainable_nav/msg_defs)
colcon build "${PKGS[@]}" --event-handlers console_direct- 2>&1 | tail -n 30
echo "ci: colcon build done in $(( $(date +%s) - start )) s"
for f in lib/explainable_nav/planner lib/explainable_nav/explainer share/explainable_nav/launch/explainable_nav.launch.py \
         share/explainable_nav/config/planner.yaml share/explainable_nav/config/explainer.yaml; do
  [ -e "install/explainable_nav/$f" ] || { echo "ci: FAILED: install/explainable_nav/$f is missing" >&2; exit 1; }
done

# colcon test: the ROS-facing subset of the suite (the whole suite runs in .ci/run's pytest step;
# twice would overrun CI's budget): messages, conversions, packaging, launch file, nodes over DDS.
set +u; source install/setup.bash; set -u
rc=0
# The same test files as docs/ros.md's recipe (test/test_ci_recipe.py keeps the two equal).
TESTS=(test/test_ros_msgs.py test/test_ros_convert.py test/test_packaging.py test/test_launch.py
       test/test_ros_nodes.py test/test_ros_robots.py test/test_ros_recorder.py test/test_ros_requests.py
       test/test_ros_action.py test/test_ros_lifecycle.py)
timeout --signal=INT --kill-after=30 1200 colcon test "${PKGS[@]}" --event-handlers console_direct- \
  --pytest-args "${TESTS[@]}" -q || rc=$?
colcon test-result --verbose || rc=$?
echo "ci: colcon test done in $(( $(date +%s) - start )) s (rc $rc)"
[ "$rc" -eq 0 ] || { echo "ci: FAILED: colcon test" >&2; exit 1; }

# The installed nodes, from the install space (not the clone, not the venv).
where=$(python -c 'import explainable_nav, explainable_nav_msgs; print(explainable_nav.__file__, explainable_nav_msgs.__file__)')
case "$where" in
  "$ws/install/"*" $ws/install/"*) echo "ci: modules from the install space: $where" ;;
  *) echo "ci: FAILED: the modules do not come from the install space: $where" >&2; exit 1 ;;
esac
timeout --signal=INT --kill-after=30 300 python "$repo/.ci/installed_nodes.py" "$ws/install"
echo "ci: colcon workspace passed in $(( $(date +%s) - start )) s"

#!/usr/bin/env bash
# Set up and run the default (fast) test suite. Slow tests and benchmarks are opt-in:
#   pytest -m slow    pytest -m bench
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
# The layering contract in pyproject.toml ([tool.importlinter]): every import points down.
lint-imports
set +e
python -m pytest -q "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: failing on purpose" >&2
  exit 1
fi
exit "$rc"

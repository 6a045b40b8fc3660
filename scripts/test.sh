#!/usr/bin/env bash
# Set up and run the default (fast) test suite. Benchmarks are opt-in (pytest -m bench), and so
# would be tests marked slow (pytest -m slow; none today).
# TEST_WORKERS=N runs N pytest workers (default 2, this machine's cores; 0 runs in this process).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
# The layering contract in pyproject.toml ([tool.importlinter]): every import points down.
lint-imports
set +e
# TEST_WORKERS pytest workers (pytest-xdist), each taking whole test files, so a file's module
# fixtures (a trained run, a built dataset) are made once; the 20 slowest tests are listed last.
python -m pytest -q -n "${TEST_WORKERS:-2}" --dist loadfile --durations=20 "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: failing on purpose" >&2
  exit 1
fi
exit "$rc"

#!/usr/bin/env bash
# Install the suite and its test tools at the versions it is tested with (constraints.txt). The
# torch pin picks the CPU build that lies on this machine's disk; a looser pin pulls a multi-GB
# CUDA build (see README for GPU machines).
set -euo pipefail
cd "$(dirname "$0")/.."
python -m pip install -q "torch==2.13.0" -c constraints.txt
python -m pip install -q -e ".[test]" -c constraints.txt

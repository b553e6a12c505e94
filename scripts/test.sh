#!/usr/bin/env bash
# Installs what is missing, builds holo (Release) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --test --vulkan
cmake --preset release >/dev/null
cmake --build --preset release
ctest --preset release -j "$(nproc)"

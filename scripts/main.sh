#!/usr/bin/env bash
# The main job: sets everything up, builds the CLI and reproduces the paper's Table 1 on the built-in simulated
# data (the quick profile: a few minutes on 2 cores after the build, 2-4 min measured; about 10 minutes from a
# fresh clone with setup and build), writing a report with tables, figures and renders to out/quick/report.md.
# Re-running continues an interrupted run.
#   SCENEFLOW_PROFILE  quick (default), standard or full
#   SCENEFLOW_OUT      output folder (default: out/<profile>)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
SCENEFLOW_TARGETS=sceneflow scripts/build.sh
sceneflow=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
profile=${SCENEFLOW_PROFILE:-quick}
out=${SCENEFLOW_OUT:-out/$profile}
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
"$sceneflow" reproduce --profile "$profile" --out "$out" --commit "$commit"
echo "main: report in $out/report.md (figures and renders beside it)"

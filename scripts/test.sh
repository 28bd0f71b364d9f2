#!/usr/bin/env bash
# The whole test suite: fetches the assets the tests read (SBERT model, ProcTHOR databases;
# a no-op when present), then runs every test of the workspace. Tests also read the real data
# in ../shared/data (override with OPENOBJECT_NAV_DATA).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-assets.sh "$@"
cargo test --workspace --locked
# The Rerun exporter is a cargo feature (the Rerun SDK more than doubles a clean build), so its tests run
# on request: OPENOBJECT_NAV_TEST_RERUN=1 bash scripts/test.sh
if [ "${OPENOBJECT_NAV_TEST_RERUN:-}" = 1 ]; then
  cargo test --locked -p oon-export -p openobject-nav --features openobject-nav/rerun
fi

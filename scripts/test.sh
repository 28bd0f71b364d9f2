#!/usr/bin/env bash
# The whole test suite: fetches the assets the tests read (SBERT model, ProcTHOR databases;
# a no-op when present) and the Debian packages the ROS 2 interop test runs, then runs every
# test of the workspace. Tests also read the real data in ../shared/data (override with
# OPENOBJECT_NAV_DATA).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-assets.sh "$@"
# The ROS 2 interop test (crates/cli/tests/ros2_interop.rs) runs Eclipse Cyclone DDS peers: the C
# library and its IDL compiler from Debian, installed here when missing.
if ! command -v idlc >/dev/null || [ ! -f /usr/include/dds/dds.h ] || ! command -v ip >/dev/null; then
  sudo=""
  if [ "$(id -u)" != 0 ]; then sudo=sudo; fi
  echo "test.sh: installing cyclonedds-dev cyclonedds-tools iproute2 (apt-get)"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get install -y -q cyclonedds-dev cyclonedds-tools iproute2 \
    || { $sudo apt-get update -q && $sudo apt-get install -y -q cyclonedds-dev cyclonedds-tools iproute2; }
fi
cargo test --workspace --locked
# The Rerun exporter is a cargo feature (the Rerun SDK more than doubles a clean build), so its tests run
# on request: OPENOBJECT_NAV_TEST_RERUN=1 bash scripts/test.sh
if [ "${OPENOBJECT_NAV_TEST_RERUN:-}" = 1 ]; then
  cargo test --locked -p oon-export -p openobject-nav --features openobject-nav/rerun
fi

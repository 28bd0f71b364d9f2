#!/usr/bin/env bash
# The main job, from a fresh clone: fetches the assets (a no-op when present), builds the
# release binary, imports the real ProcTHOR house and prints its summary. Pass another
# ProcTHOR house file as the first argument to use that one instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-assets.sh
data="${OPENOBJECT_NAV_DATA:-../shared/data}"
house="${1:-$data/procthor-houses/procthor_train_1.json}"
[ -f "$house" ] || { echo "demo: no house file at $house (pass a ProcTHOR house JSON as the first argument)" >&2; exit 1; }
out="out/demo"
mkdir -p "$out"
cargo build --release --locked -q -p openobject-nav
bin=target/release/openobject-nav
"$bin" scene import-procthor "$house" --out "$out/scene.json"
"$bin" scene show "$out/scene.json"
echo
"$bin" embed "furniture for holding objects" "wooden table" "red apple" "black cup" "a dark mug"

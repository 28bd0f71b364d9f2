#!/usr/bin/env bash
# The main job, from a fresh clone: fetches the assets (a no-op when present), builds the
# release binary, imports the real ProcTHOR house, builds its Carrier-Relationship Scene
# Graph, shows it, scores it against the house's ground truth and answers a few queries; then
# scans the house with the simulated robot, fuses the scan into an instance map, scores the
# map and builds the graph from it; then navigates to three goals in the house with that
# graph, the objects moving between goals, and draws the paths.
# Pass another ProcTHOR house file as the first argument to use that one instead.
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
"$bin" graph build --scene "$out/scene.json" --out "$out/crsg.json"
echo
"$bin" graph show "$out/crsg.json" > "$out/tree.txt"
head -n 40 "$out/tree.txt"
echo "   … (the whole tree: $out/tree.txt)"
echo
"$bin" graph eval --scene "$out/scene.json" --graph "$out/crsg.json" > "$out/eval.txt"
head -n 9 "$out/eval.txt"
for goal in "the kettle on the kitchen counter" "a book in the bedroom" "something to drink from"; do
  echo
  echo "query: $goal"
  "$bin" query --graph "$out/crsg.json" --top 3 "$goal"
done
echo
echo "== the same house from RGB-D: a simulated scan, fused into an instance map"
"$bin" sim record --scene "$out/scene.json" --out "$out/scan"
"$bin" map --frames "$out/scan" --out "$out/map.json"
"$bin" map eval --map "$out/map.json" --scene "$out/scene.json" --frames "$out/scan"
"$bin" graph build --map "$out/map.json" --out "$out/crsg-from-scan.json"
echo
echo "== navigation with the scan's graph: three goals, objects moved between them"
"$bin" navigate --scene "$out/scene.json" --graph "$out/crsg-from-scan.json" --seed 1 \
  --goal "the kettle on the kitchen counter" --goal "a book in the bedroom" --goal "the remote control" \
  --trace "$out/trace.jsonl" --top-down "$out/paths.png"
echo
echo "files in $out/: scene.json (the house), crsg.json (its graph), tree.txt, eval.txt,"
echo "scan/ (RGB-D frames + detections), map.json (the instance map), crsg-from-scan.json,"
echo "trace.jsonl (every navigation decision), paths.png (the robot's paths from above)"

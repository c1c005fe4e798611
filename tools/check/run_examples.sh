#!/usr/bin/env bash
# Run every example scene, `mamma demo` and `mamma run --accuracy 1mm` on phantom-ml with the
# release binary, and keep their summary.json files (and stdout/stderr) in DEST; compare two such
# directories with tools/check/summary_diff.py (wall times and peak memory ignored).
#   tools/check/run_examples.sh /tmp/before && ... && tools/check/summary_diff.py /tmp/before /tmp/after
set -u
dest=$1; bin=${2:-./target/release/mamma}; runs=${TMPDIR:-/tmp}/mamma-check-runs
mkdir -p "$dest"
rm -f "$dest/rc.txt"
for s in examples/scenes/*.toml; do
  n=$(basename "$s" .toml)
  $bin -q run "$s" --out "$runs/$n" --force > "$dest/$n.stdout" 2> "$dest/$n.stderr"; echo "$n rc=$?" >> "$dest/rc.txt"
  cp "$runs/$n/summary.json" "$dest/$n.json"
done
$bin -q demo --out "$runs/demo" --force > "$dest/demo.stdout" 2> "$dest/demo.stderr"; echo "demo rc=$?" >> "$dest/rc.txt"
cp "$runs/demo/summary.json" "$dest/demo.json"
$bin -q run examples/scenes/phantom-ml.toml --accuracy 1mm --out "$runs/acc" --force > "$dest/accuracy.stdout" 2> "$dest/accuracy.stderr"; echo "accuracy rc=$?" >> "$dest/rc.txt"
cp "$runs/acc/summary.json" "$dest/accuracy.json"

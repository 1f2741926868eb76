#!/usr/bin/env bash
# Seeds the fuzz corpora: the shipped layouts (every walk, bodies and pace: SPEC §9-§11)
# and the corpus layouts for `layout`; a valid small policy file (3x3 house) and one
# planned on demand (4x3, two obstacles, four slices), both with 512-byte pages, for
# `policy_file`; simulated experience logs of the default house and of two walkers with
# headings (the first byte picks the house, see fuzz_targets/experience.rs) for
# `experience`; the example occupancy map's image and YAML for `map`. Then run e.g.
#   cargo +nightly fuzz run -O layout corpus/layout -- -max_total_time=600 -max_len=2048
#   cargo +nightly fuzz run -O policy_file corpus/policy_file -- -max_total_time=600 -max_len=262144
#   cargo +nightly fuzz run -O experience corpus/experience -- -max_total_time=600 -max_len=16384
#   cargo +nightly fuzz run -O map corpus/map -- -max_total_time=600 -max_len=32768
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p corpus/layout corpus/policy_file corpus/experience
cp ../crates/core/layouts/*.toml ../tests/corpus/layouts/*.toml corpus/layout/
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
hh() { cargo run --quiet --manifest-path ../Cargo.toml -- "$@"; }
small_pages() { python3 -c "import sqlite3,sys; db=sqlite3.connect(sys.argv[1]); db.execute('PRAGMA page_size = 512'); db.execute('VACUUM'); db.close()" "$1"; }
printf 'width = 3\nheight = 3\n[[furniture]]\nname = "table"\ncells = [[2, 2]]\n' > "$tmp/tiny.toml"
hh train --layout "$tmp/tiny.toml" --episodes 300 --eval-episodes 50 --block 100 --seeds 2 --quiet \
    --out "$tmp/tiny.sqlite" > /dev/null
small_pages "$tmp/tiny.sqlite"
cp "$tmp/tiny.sqlite" corpus/policy_file/tiny.sqlite
printf 'width = 4\nheight = 3\n[obstacles]\ncount = 2\n' > "$tmp/two.toml"
hh train --learner model --on-demand --layout "$tmp/two.toml" --episodes 200 --eval-episodes 10 --quiet \
    --out "$tmp/two.sqlite" > /dev/null
hh plan "$tmp/two.sqlite" --humans 0,0 --balls 1,0 2,0 3,0 > /dev/null 2>&1
small_pages "$tmp/two.sqlite"
cp "$tmp/two.sqlite" corpus/policy_file/on-demand.sqlite
hh simulate --episodes 3 --out "$tmp/default.jsonl" > /dev/null
{ printf '\000'; head -c 8000 "$tmp/default.jsonl"; } > corpus/experience/default.bin
hh simulate --episodes 3 --layout ../crates/core/layouts/two-heading.toml --out "$tmp/heading.jsonl" > /dev/null
{ printf '\001'; head -c 8000 "$tmp/heading.jsonl"; } > corpus/experience/two-heading.bin
# Maps: the example flat's image (and a small one) behind a parameter byte and a
# cell byte, and its YAML behind a byte that picks the YAML alone.
mkdir -p corpus/map
{ printf '\001\004'; cat ../examples/maps/flat.pgm; } > corpus/map/flat.bin
{ printf '\013\042'; printf 'P5\n6 4\n255\n'; head -c 24 /dev/zero | tr '\0' '\376'; } > corpus/map/small.bin
{ printf '\000\000'; cat ../examples/maps/flat.yaml; } > corpus/map/yaml.bin
echo "seeded $(ls corpus/layout | wc -l) layouts, $(ls corpus/policy_file | wc -l) policy files," \
    "$(ls corpus/experience | wc -l) experience logs, $(ls corpus/map | wc -l) maps"

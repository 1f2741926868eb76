#!/usr/bin/env bash
# Seeds the fuzz corpora: the default layout and the corpus layouts for `layout`, a
# valid small policy file (3x3 house, 512-byte pages) for `policy_file`. Then run e.g.
#   cargo +nightly fuzz run -O layout corpus/layout -- -max_total_time=300 -max_len=2048
#   cargo +nightly fuzz run -O policy_file corpus/policy_file -- -max_total_time=300 -max_len=65536
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p corpus/layout corpus/policy_file
cp ../crates/core/layouts/default.toml ../tests/corpus/layouts/*.toml corpus/layout/
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'width = 3\nheight = 3\n[[furniture]]\nname = "table"\ncells = [[2, 2]]\n' > "$tmp/tiny.toml"
cargo run --quiet --manifest-path ../Cargo.toml -- train --layout "$tmp/tiny.toml" --episodes 300 \
    --eval-episodes 50 --block 100 --seeds 2 --quiet --out "$tmp/tiny.sqlite" > /dev/null
sqlite3 "$tmp/tiny.sqlite" "PRAGMA page_size = 512; VACUUM;"
cp "$tmp/tiny.sqlite" corpus/policy_file/tiny.sqlite
echo "seeded $(ls corpus/layout | wc -l) layouts and corpus/policy_file/tiny.sqlite"

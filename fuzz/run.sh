#!/usr/bin/env sh
# Runs every fuzz target for SECONDS each (default 60) from the seeds in fuzz/seeds/.
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and a nightly toolchain; a scheduled job,
# not part of CI (CI checks the same invariants on stable: tests/parsers_fuzz.rs).
set -eu
cd "$(dirname "$0")"
seconds="${1:-60}"
for target in design_config system_file matrix_market structure_file; do
    mkdir -p "corpus/$target"
    cp seeds/"$target"/* "corpus/$target/" 2>/dev/null || true
    cargo +nightly fuzz run "$target" "corpus/$target" -- -max_total_time="$seconds" -max_len=4096
done

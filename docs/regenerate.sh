#!/bin/sh
# Regenerates the README's images in docs/ from the current code (about 4 minutes):
#   sh docs/regenerate.sh
set -eu
cd "$(dirname "$0")/.."
cargo build --release --quiet
nppf=target/release/nppf
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$nppf" reproduce --out "$tmp/paper" > /dev/null
cp "$tmp/paper/fig05b.png" docs/fig05b.png
cp "$tmp/paper/beyond_beta_regimes.png" docs/beta_regimes.png
"$nppf" design --out "$tmp/design" > /dev/null
cp "$tmp/design/frf_nppf.png" docs/frf_nppf.png
"$nppf" design --structure builtin:testbed-beam --mode 1 --out "$tmp/beam" > /dev/null
cp "$tmp/beam/frf_nppf.png" docs/frf_nppf_beam.png
"$nppf" loci --controller nppf --g 0.05 --plot "$tmp/loci_nppf.png" > /dev/null
cp "$tmp/loci_nppf.png" docs/loci_nppf.png
echo "docs/: fig05b.png beta_regimes.png frf_nppf.png frf_nppf_beam.png loci_nppf.png regenerated"

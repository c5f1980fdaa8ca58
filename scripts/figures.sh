#!/usr/bin/env bash
# Remake every figure of the README and the book (docs/figures.toml) from the
# shipped scenarios, in place. Without arguments it writes them; with
# `--check` it only compares (what CI does through `cargo test`); with
# `--ci` it writes only the figures CI checks (the others take minutes or
# need the Python package).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "--check" ]]; then
    exec cargo test --release --test figures
fi
if [[ "${1:-}" == "--ci" ]]; then
    IMPLAB_FIGURES_WRITE=ci exec cargo test --release --test figures -- --nocapture
fi
IMPLAB_FIGURES_WRITE=1 cargo test --release --test figures -- --nocapture

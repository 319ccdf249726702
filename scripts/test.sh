#!/usr/bin/env bash
# The test suite: formatting, lints and the library's import graph; the Rust tests (unit tests
# beside the code, integration tests under tests/); then the Python package, installed from this
# checkout into .venv and tested with pytest. Tests that need the ACRONYM dev set use
# ../shared/acronym (or $MJGRASP_ACRONYM): skipped without it, failed without it under CI=true.
# Arguments go to `cargo test`.
source "$(dirname "$0")/env.sh"
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets --quiet -- -D warnings
python3 scripts/module-graph.py > /dev/null
cargo test --release "$@"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "./python[test]"
.venv/bin/python -m pytest -q -p no:cacheprovider --import-mode=importlib python/tests

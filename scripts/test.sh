#!/usr/bin/env bash
# The test suite: formatting, lints and the library's import graph; the Rust tests (unit tests
# beside the code, integration tests under tests/); then the Python package, built once as the
# wheel (scripts/build-wheel.sh), installed into .venv for python/tests (which compare it with the
# binary), and installed again into a scratch venv outside the checkout with no Rust toolchain on
# PATH for python/wheel-tests (scripts/test-wheel.sh). Tests that need the ACRONYM dev set use
# ../shared/acronym (or $MJGRASP_ACRONYM): skipped without it, failed without it under CI=true;
# the HTML report's browser test needs chromium-headless-shell, installed here where missing.
# Arguments go to `cargo test`.
source "$(dirname "$0")/env.sh"
scripts/fetch-chromium.sh
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets --quiet -- -D warnings
python3 scripts/dev/module-graph.py > /dev/null
cargo test --release "$@"
wheel=$(scripts/build-wheel.sh | tail -1)
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet --force-reinstall --no-deps "$wheel"
.venv/bin/python -m pip install --quiet "$wheel[test]"
.venv/bin/python -m pytest -q -p no:cacheprovider --import-mode=importlib python/tests
scripts/test-wheel.sh "$wheel"

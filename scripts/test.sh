#!/usr/bin/env bash
# The test suite (unit tests beside the code, integration tests under tests/). Tests that need
# the ACRONYM dev set use ../shared/acronym (or $MJGRASP_ACRONYM) and are skipped without it.
source "$(dirname "$0")/env.sh"
cargo test --release "$@"

#!/usr/bin/env bash
# Installs Debian's chromium-headless-shell where it is missing, for the HTML report's browser
# test (tests/html_report.rs renders WebGL with SwiftShader; no display or GPU is needed).
# Needs root or sudo; the apt lists are refreshed only if the first try finds no package.
set -euo pipefail
command -v chromium-headless-shell > /dev/null && exit 0
sudo=""
[ "$(id -u)" = 0 ] || sudo=sudo
install() { DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends chromium-headless-shell > /dev/null; }
echo "installing chromium-headless-shell (apt)" >&2
install || { $sudo apt-get update -q > /dev/null && install; }

# Sourced by the project's scripts: fetches MuJoCo if needed. The build finds it through
# .cargo/config.toml and bakes its folder into the binaries' rpath, so nothing else is exported.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/fetch-mujoco.sh"
cd "$ROOT"

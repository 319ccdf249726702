"""PEP 517 backend: maturin's, after fetching the libmujoco 3.17.0 that mujoco-rs links against
(scripts/fetch-mujoco.sh, idempotent: the PyPI wheel's library into third_party/mujoco/lib) and
the three.js modules the HTML report inlines (scripts/fetch-three.sh, from npm)."""
import os
import subprocess

from maturin import *  # noqa: F401,F403 - the hooks pip calls
from maturin import build_wheel as _build_wheel, build_editable as _build_editable

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _fetch_native_parts():
    for script in ("fetch-mujoco.sh", "fetch-three.sh"):
        subprocess.run([os.path.join(_ROOT, "scripts", script)], check=True)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _fetch_native_parts()
    return _build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _fetch_native_parts()
    return _build_editable(wheel_directory, config_settings, metadata_directory)

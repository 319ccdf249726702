"""Type stubs of the Rust extension (python/src/lib.rs); use the wrappers in ``mjgrasp``."""

from typing import Callable, Optional

import numpy as np

__version__: str
MUJOCO_VERSION: str

def evaluate(
    object: str,
    grasps_file: Optional[str],
    grasps_array: Optional[np.ndarray],
    protocol: str,
    gripper: Optional[str],
    format: Optional[str],
    convention: Optional[str],
    threads: Optional[int],
    seed: int,
    sample: Optional[int],
    dataset: Optional[str],
    density: float,
    decomposition: Optional[str],
    cache: Optional[str],
    force_gripper: bool,
    out: Optional[str],
    worker: list[str],
    progress: Optional[Callable[[int, int], object]],
) -> tuple[list[str], str]: ...
def protocol(name: str) -> str: ...
def protocol_names() -> list[str]: ...
def decompose_worker(request: str, response: str) -> None: ...
def cli(argv: list[str], worker: list[str]) -> int: ...

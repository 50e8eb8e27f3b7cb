"""Type stubs of the extension module (python/src): the Policy class and the two entry
points the package wraps (`lawer.fit`, `lawer.train`)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Policy:
    """A LAWER policy snapshot, evaluated by lawer-runtime (f32, or fixed point when
    quantized): the code and arithmetic of the microcontroller."""

    @staticmethod
    def load(source: Union[bytes, str, "os.PathLike[str]"]) -> "Policy":
        """A policy from snapshot bytes or a snapshot file, checked by the runtime's loader;
        `ValueError` if it is no valid snapshot."""
    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the snapshot through a temporary file and a rename."""
    def to_bytes(self) -> bytes:
        """The snapshot bytes."""
    @property
    def state_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def quantized(self) -> bool: ...
    def evaluate(
        self, observations: npt.ArrayLike
    ) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], Any]:
        """(mean, std, kernel_weight) of eq. 15: (N, A), (N, A), (N,) for (N, S) input;
        (A,), (A,), float for one (S,) observation."""
    def act(self, observations: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """The exploration-free action (the mean): (N, A) or (A,)."""
    def sample(
        self, observations: npt.ArrayLike, rng: Optional[np.random.Generator] = None
    ) -> npt.NDArray[np.float32]:
        """clip(mean + std * z), z standard normal drawn from rng."""
    def compact(self, budget: int, *, quantize: bool = False) -> "Policy":
        """At most `budget` support points (`lawer compact`), f32 or fixed point."""
    def quantize(self) -> "Policy":
        """The same support as a fixed-point snapshot (cores without an FPU)."""
    def info(self) -> Dict[str, Any]:
        """What `lawer inspect --json` prints."""

def fit(arrays: Dict[str, npt.NDArray[np.float64]], argv: List[str]) -> Tuple[Policy, str]: ...
def train(
    env: Any,
    *,
    state_dim: int,
    action_low: Sequence[float],
    action_high: Sequence[float],
    f32_actions: bool,
    angle_dims: Sequence[int],
    gamma: float,
    bandwidth: Optional[Sequence[float]],
    selection: str,
    collections: int,
    episodes: int,
    steps: int,
    iterations: int,
    tau: Optional[float],
    evaluation_episodes: int,
    offline_choice: bool,
    per_cell: int,
    hold: int,
    seed: int,
    progress: bool,
) -> Tuple[Policy, str]: ...

"""The paper's PD as a policy with SB3's ``predict`` interface (a zero residual).

The PD itself always runs inside the env at 10 kHz; as a policy it adds nothing. PD + feedforward
differs in the env it needs (``feedforward=True``), which it declares in ``env_kwargs`` so that one
evaluation path (``agents.benchmark``) serves classical and learned controllers alike.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class PDPolicy:
    """Zero residual: the paper's local PD law (2.19) alone.

    :param name: label in benchmark tables.
    """

    env_kwargs: dict[str, Any] = {}

    def __init__(self, name: str = "PD") -> None:
        self.name = name

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return a zero action of the right shape (batched when the observation is) and no state."""
        obs = np.asarray(observation)
        shape = (3,) if obs.ndim == 1 else (obs.shape[0], 3)
        return np.zeros(shape, dtype=np.float32), state


class PDFeedforwardPolicy(PDPolicy):
    """Zero residual on top of PD + nominal voltage u^o of the reference frame (a stronger baseline)."""

    env_kwargs = {"feedforward": True}

    def __init__(self, name: str = "PD+FF") -> None:
        super().__init__(name)

"""Box: the Lees–Edwards box of a frame (pure Python: the file readers need no compiled part)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """A cubic Lees–Edwards box: side ``length`` L, cumulative ``strain`` γ, shear ``rate`` γ̇ (flow x, gradient y).

    The image one box up in y sits at x + Δ, with the offset Δ = γL mod L; the equivalent triclinic cell has the
    edges (L,0,0), (Δ',L,0), (0,0,L) with Δ' folded into (−L/2, L/2].
    """

    length: float
    strain: float = 0.0
    rate: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.length, (int, float, np.number)) and self.length > 0):
            raise ValueError(f"length must be a number > 0, not {self.length!r}")

    @property
    def offset(self) -> float:
        """Δ = γL mod L, in [0, L)."""
        o = np.fmod(self.strain * self.length, self.length)
        return float(o + self.length if o < 0 else o)

    @property
    def edges(self) -> np.ndarray:
        """The 3 × 3 triclinic edge matrix (rows), as trajectory.h5's box/edges."""
        tilt = self.offset
        if tilt > 0.5 * self.length:
            tilt -= self.length
        L = self.length
        return np.array([[L, 0.0, 0.0], [tilt, L, 0.0], [0.0, 0.0, L]])

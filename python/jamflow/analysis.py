"""Analysis functions on numpy arrays, for a jamflow frame or a configuration from elsewhere.

Each is the engine's own C++ code (bound, not rewritten), so a frame analysed here gives what ``jamflow run`` and
``jamflow analyze`` compute from it:

- :func:`min_image`       Lees–Edwards minimum image of separations (``LeesEdwardsBox::minImage``)
- :func:`wrap`            positions into [0, L)³ through the Lees–Edwards lattice (``LeesEdwardsBox::wrap``)
- :func:`neighbor_pairs`  pairs closer than a cutoff (the engine's neighbour list, then the minimum image)
- :func:`mobility`        m_i = exp(−v_i² / ⟨v²⟩) from fluctuation velocities
- :func:`heterogeneity`   H(r) of δm_i = m_i − ⟨m⟩ over one or more frames, and its lengths ξ and ξ₀
- :func:`order_parameters` Q6 and the layering order parameter (the ordering guard)

Positions must be wrapped into [0, L)³ (as jamflow writes them; :func:`wrap` maps others there); velocities are fluctuation velocities
v = ṙ − γ̇ (y − L/2) eₓ (jamflow's trajectory.h5 and :attr:`Simulation.velocities` hold those).
"""
from __future__ import annotations

from typing import Iterable, Optional, Sequence, Tuple

import numpy as np

from . import _jamflow
from .box import Box


def _n3(name: str, a: object) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), not {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _box(box: Box) -> Box:
    if not isinstance(box, Box):
        raise ValueError(f"box must be a jamflow.Box, not {type(box).__name__}")
    return box


def min_image(separations: np.ndarray, box: Box) -> np.ndarray:
    """The Lees–Edwards minimum image of separations r_i − r_j, shape (M, 3) → (M, 3)."""
    b = _box(box)
    return _jamflow.min_image(_n3("separations", separations), b.length, b.strain, b.rate)


def wrap(positions: np.ndarray, box: Box) -> np.ndarray:
    """Positions from anywhere (unwrapped, another code's convention) mapped into [0, L)³ through the Lees–Edwards
    lattice (a y crossing shifts x by ∓Δ), as the engine wraps its particles; shape (N, 3) → (N, 3)."""
    b = _box(box)
    return _jamflow.wrap(_n3("positions", positions), b.length, b.strain, b.rate)


def neighbor_pairs(positions: np.ndarray, box: Box, cutoff: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair i < j closer than ``cutoff`` under the Lees–Edwards minimum image.

    Returns ``(pairs, separations, distances)``: int64 (M, 2) indices sorted by (i, j), float (M, 3) minimum-image
    r_i − r_j, float (M,) |r_i − r_j|. Contacts of unit spheres: ``cutoff=1.0``.
    """
    b = _box(box)
    if isinstance(cutoff, bool) or not isinstance(cutoff, (int, float, np.number)) or not cutoff > 0:
        raise ValueError(f"cutoff must be a number > 0, not {cutoff!r}")
    p = _n3("positions", positions)
    if np.any(p < 0) or np.any(p >= b.length):
        raise ValueError("positions must be wrapped into [0, L)")
    return _jamflow.neighbor_pairs(p, b.length, b.strain, b.rate, float(cutoff))


def mobility(velocities: np.ndarray) -> np.ndarray:
    """m_i = exp(−v_i² / ⟨v²⟩) of fluctuation velocities, shape (N, 3) → (N,)."""
    return _jamflow.mobility(_n3("velocities", velocities))


def order_parameters(positions: np.ndarray, box: Box, q6_cutoff: float = 1.2) -> dict:
    """Q6 over bonds shorter than ``q6_cutoff`` and the layering order parameter; keys q6, bonds, layering,
    layer_spacing (docs/analysis.md gives the amorphous floors and the thresholds of the ordering guard)."""
    b = _box(box)
    return _jamflow.order_parameters(_n3("positions", positions), b.length, b.strain, b.rate, float(q6_cutoff))


def heterogeneity(frames: Iterable[Tuple[np.ndarray, np.ndarray, Box]], bin: float = 0.05,
                  r_min: Optional[float] = None) -> dict:
    """H(r) of the mobility field over frames of ``(positions, velocities, box)``, and its correlation lengths.

    Returns a dict: ``r``, ``H``, ``H_err``, ``pair_count`` (row 0 is r = 0, H(0) = ⟨δm²⟩), ``xi`` and ``xi_err``
    (the tail fit beyond ``r_min``, default 2 diameters; jackknife errors over frames, NaN for one frame),
    ``xi_zero`` and ``xi_zero_err`` (first zero crossing), ``frames``. The same estimator as the runs' hr.csv.
    """
    if isinstance(bin, bool) or not isinstance(bin, (int, float, np.number)) or not bin > 0:
        raise ValueError(f"bin must be a number > 0, not {bin!r}")
    acc = _jamflow.HrAccumulator(float(bin), 2.0 if r_min is None else float(r_min))
    for k, frame in enumerate(frames):
        try:
            positions, velocities, box = frame
        except (TypeError, ValueError):
            raise ValueError(f"frame {k} must be (positions, velocities, box)") from None
        b = _box(box)
        acc.add(_n3("positions", positions), _n3("velocities", velocities), b.length, b.strain, b.rate)
    if acc.snapshots == 0:
        raise ValueError("frames is empty")
    out = dict(acc.table())
    out["xi"], out["xi_err"] = acc.xi()
    out["xi_zero"], out["xi_zero_err"] = acc.xi_zero()
    out["frames"] = acc.snapshots
    return out


__all__: Sequence[str] = ["Box", "min_image", "wrap", "neighbor_pairs", "mobility", "order_parameters", "heterogeneity"]

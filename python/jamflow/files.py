"""Run and Study: the directories ``jamflow run`` and ``jamflow study`` write, read into numpy (docs/formats.md)."""
from __future__ import annotations

import csv
import io
import json
import math
import os
import tomllib
from pathlib import Path
from typing import Iterator, List, Optional, Tuple, Union

import numpy as np

from .box import Box

PathLike = Union[str, "os.PathLike[str]"]


def read_csv(path: PathLike) -> np.ndarray:
    """A jamflow CSV file (a header line of names, then numbers; "nan" allowed) as a structured array of float64,
    or of strings for columns that are not numbers (a study's ``dir``)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file")
    names, body = rows[0], rows[1:]
    columns = []
    for k, name in enumerate(names):
        values = [r[k] if k < len(r) else "nan" for r in body]
        try:
            columns.append((name, np.array([float(v) for v in values], dtype=np.float64)))
        except ValueError:
            columns.append((name, np.array(values, dtype=str)))
    dtype = [(name, col.dtype) for name, col in columns]
    out = np.empty(len(body), dtype=dtype)
    for name, col in columns:
        out[name] = col
    return out


def _frame(table: np.ndarray):
    try:
        import pandas  # optional
    except ImportError:
        raise ImportError("pandas is not installed (Debian: python3-pandas); the numpy array is .thermo") from None
    return pandas.DataFrame.from_records(table)


class Run:
    """A run directory written by ``jamflow run`` (or a study point).

    Attributes and methods read the files on demand: :attr:`config` (config.toml), :attr:`thermo` (thermo.csv as a
    structured array; :meth:`thermo_frame` as a pandas DataFrame), :attr:`summary` (summary.json), :meth:`vacf`
    (C_V(t)), :meth:`msd`, :meth:`hr` (H(r)), :meth:`sk`, and :meth:`frames` / :meth:`frame` of trajectory.h5 with
    their Lees–Edwards boxes (h5py).
    """

    def __init__(self, directory: PathLike) -> None:
        self.path = Path(directory)
        if not self.path.is_dir():
            raise ValueError(f"directory: '{self.path}' is not a directory")
        if not (self.path / "config.toml").exists():
            raise ValueError(f"directory: '{self.path}' holds no config.toml (not a jamflow run directory)")

    def _file(self, name: str) -> Path:
        p = self.path / name
        if not p.exists():
            raise FileNotFoundError(f"{p}: not written by this run (docs/formats.md says when it is)")
        return p

    @property
    def config(self) -> dict:
        """The resolved config, as nested dicts."""
        return tomllib.loads(self._file("config.toml").read_text())

    @property
    def thermo(self) -> np.ndarray:
        """thermo.csv: one row per output.thermo_every of strain; columns step, time, strain, S, P, T, z, parts…"""
        return read_csv(self._file("thermo.csv"))

    def thermo_frame(self):
        """thermo.csv as a pandas DataFrame (needs pandas)."""
        return _frame(self.thermo)

    @property
    def summary(self) -> dict:
        """summary.json: block-averaged means and errors over the measured window, τ, D, ξ, timings."""
        return json.loads(self._file("summary.json").read_text())

    def vacf(self) -> np.ndarray:
        """C_V(t) (vacf.csv): columns t, C_V, C_Vx, C_Vy, C_Vz."""
        return read_csv(self._file("vacf.csv"))

    def msd(self) -> np.ndarray:
        """Non-affine mean-square displacement (msd.csv): columns t, msd, msd_x, msd_y, msd_z."""
        return read_csv(self._file("msd.csv"))

    def hr(self) -> np.ndarray:
        """H(r) (hr.csv): columns r, H, pair_count, H_err."""
        return read_csv(self._file("hr.csv"))

    def sk(self) -> np.ndarray:
        """S_m(k) (sk.csv)."""
        return read_csv(self._file("sk.csv"))

    def _h5(self):
        try:
            import h5py
        except ImportError:
            raise ImportError("h5py is not installed (Debian: python3-h5py)") from None
        return h5py.File(self._file("trajectory.h5"), "r")

    def frame_count(self) -> int:
        """Number of frames in trajectory.h5."""
        with self._h5() as f:
            return int(f["particles/all/position/value"].shape[0])

    def frame(self, k: int = -1) -> Tuple[np.ndarray, np.ndarray, Box]:
        """Frame k of trajectory.h5 (negative: from the end) as (positions, fluctuation velocities, Box)."""
        with self._h5() as f:
            n = f["particles/all/position/value"].shape[0]
            if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not -n <= k < n:
                raise ValueError(f"k must be an integer frame index in [-{n}, {n}), not {k!r}")
            return self._read(f, int(k) % n)

    def frames(self) -> Iterator[Tuple[np.ndarray, np.ndarray, Box]]:
        """Every frame of trajectory.h5 in order, as :meth:`frame` gives them."""
        with self._h5() as f:
            for k in range(f["particles/all/position/value"].shape[0]):
                yield self._read(f, k)

    @staticmethod
    def _read(f, k: int) -> Tuple[np.ndarray, np.ndarray, Box]:
        r = np.asarray(f["particles/all/position/value"][k], dtype=np.float64)
        v = np.asarray(f["particles/all/velocity/value"][k], dtype=np.float64)
        length = float(f["particles/all/box/edges/value"][k][0][0])
        rate = float(f["observables/shear_rate/value"][k])
        offset = float(f["particles/all/lees_edwards/offset/value"][k][0])
        # The box's strain is known modulo 1 (the image offset); that is all any Lees–Edwards quantity needs.
        return r, v, Box(length, offset / length, rate)

    def __repr__(self) -> str:
        return f"jamflow.Run('{self.path}')"


class Study:
    """A study directory written by ``jamflow study``: :attr:`table` (summary.csv, one row per point),
    :attr:`exponents` (exponents.json: value, error, method of each), :meth:`exponent`, :attr:`left_out` and
    :meth:`run` for a point's own directory."""

    def __init__(self, directory: PathLike) -> None:
        self.path = Path(directory)
        if not (self.path / "summary.csv").exists():
            raise ValueError(f"directory: '{self.path}' holds no summary.csv (not a finished jamflow study)")

    @property
    def table(self) -> np.ndarray:
        """summary.csv as a structured array (N, rate, seed, S, S_err, …, dir)."""
        return read_csv(self.path / "summary.csv")

    def table_frame(self):
        """summary.csv as a pandas DataFrame (needs pandas)."""
        return _frame(self.table)

    @property
    def exponents(self) -> dict:
        """exponents.json: every fitted exponent with ``value``, ``err``, ``method``, and the study's bookkeeping
        under ``study``."""
        p = self.path / "exponents.json"
        if not p.exists():
            raise FileNotFoundError(f"{p}: the study wrote no fits yet")
        return json.loads(p.read_text())

    def exponent(self, name: str) -> Tuple[float, float]:
        """(value, error) of one exponent, e.g. ``"inv_delta_S"``; NaN for a fit that could not be made."""
        e = self.exponents
        if name not in e or name == "study":
            raise ValueError(f"name: no exponent '{name}' (have: {', '.join(k for k in e if k != 'study')})")
        entry = e[name]
        def num(x: object) -> float:
            return float(x) if isinstance(x, (int, float)) else math.nan
        return num(entry.get("value")), num(entry.get("err"))

    @property
    def left_out(self) -> dict:
        """Points the fits did not use: ``ordered`` (directories whose ordering guard fired) and ``unfinished``
        (points of the study not finished when the fits were made)."""
        s = self.exponents.get("study", {})
        return {"ordered": list(s.get("ordered_points", [])),
                "unfinished": int(s.get("points", 0)) - int(s.get("finished", 0))}

    def run(self, point: Union[int, str]) -> Run:
        """The Run of a point: its row number in :attr:`table`, or its directory relative to the study."""
        if isinstance(point, (int, np.integer)) and not isinstance(point, bool):
            dirs = self.table["dir"]
            if not 0 <= point < len(dirs):
                raise ValueError(f"point: row {point} is not in [0, {len(dirs)})")
            point = str(dirs[point])
        return Run(self.path / str(point))

    def __repr__(self) -> str:
        return f"jamflow.Study('{self.path}')"

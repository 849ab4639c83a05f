"""Simulation: one state point stepped in-process by jamflow's engine (C++ ``jamflow::Simulation``)."""
from __future__ import annotations

import os
import tomllib
from typing import TYPE_CHECKING, Callable, Mapping, Optional, Union

import numpy as np

from . import _jamflow
from .box import Box

NumericalError = _jamflow.NumericalError
PathLike = Union[str, "os.PathLike[str]"]
if TYPE_CHECKING:
    from .files import Run

# Keyword arguments and the config keys they set (every other key: `settings`, e.g. {"run.dt": 0.01}).
_KEYWORDS = {"n": "system.n", "phi": "system.phi", "seed": "system.seed", "dispersity": "system.dispersity",
             "rate": "shear.rate"}


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    return repr(v)


def _overrides(n, phi, rate, seed, dispersity, settings) -> list:
    """section.key=value overrides of the keyword arguments and `settings` (types checked here, ranges by the
    engine's config table)."""
    given = {"n": n, "phi": phi, "rate": rate, "seed": seed, "dispersity": dispersity}
    for name in ("n", "seed"):
        v = given[name]
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer))):
            raise ValueError(f"{name} must be an integer, not {v!r}")
    for name in ("phi", "rate"):
        v = given[name]
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float, np.number))):
            raise ValueError(f"{name} must be a number, not {v!r}")
    if settings is not None and not isinstance(settings, Mapping):
        raise ValueError(f"settings must be a mapping of config keys to values, not {type(settings).__name__}")
    for k, v in given.items():
        if v is not None and _KEYWORDS[k] in (settings or {}):
            raise ValueError(f"{k} is given twice: as {k}= and as settings['{_KEYWORDS[k]}']")
    out = [f"{_KEYWORDS[k]}={_value(v)}" for k, v in given.items() if v is not None]
    return out + [f"{k}={_value(v)}" for k, v in (settings or {}).items()]


def _threads(value: Optional[int]) -> Optional[int]:
    """A thread count as given (None: the engine's choice), checked."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
        raise ValueError(f"threads must be an integer >= 1, not {value!r}")
    return None if value is None else int(value)


class _naming_arguments:
    """Prefixes the engine's ValueError (which names the config key) with the keyword argument that set it."""

    def __enter__(self):
        return self

    def __exit__(self, kind, error, tb):
        if kind is ValueError:
            names = [k for k, key in _KEYWORDS.items() if key in str(error)]
            if names:
                raise ValueError(f"{names[0]}: {error}") from None
        return False


def run(directory: PathLike, n: Optional[int] = None, phi: Optional[float] = None, rate: Optional[float] = None,
        seed: Optional[int] = None, dispersity: Optional[str] = None, threads: Optional[int] = None, *,
        config: Optional[PathLike] = None, settings: Optional[Mapping[str, object]] = None,
        start_from: Optional[PathLike] = None, resume: bool = False, force: bool = False,
        quiet: bool = True) -> "Run":
    """``jamflow run -o DIRECTORY …`` in this process: the same engine and the same files (thermo.csv,
    summary.json, vacf.csv, msd.csv, hr.csv, trajectory.h5, checkpoints), returned as a :class:`Run`.

    Arguments as for :class:`Simulation`; ``start_from`` is ``--from`` (a run directory, a LAMMPS data file or a
    GSD file), ``resume`` and ``force`` as the CLI's. The GIL is released while it runs. Ctrl-C writes a
    checkpoint and raises KeyboardInterrupt (continue with ``resume=True``).

    Raises:
        ValueError: bad input (the message names it; nothing existing is overwritten).
        NumericalError: the run blew up (the last good checkpoint is kept).
    """
    from .files import Run

    overrides = _overrides(n=n, phi=phi, rate=rate, seed=seed, dispersity=dispersity, settings=settings)
    threads = _threads(threads)
    with _naming_arguments():
        rc = _jamflow.run_command(os.fspath(directory), os.fspath(config) if config is not None else "", overrides,
                                  os.fspath(start_from) if start_from is not None else "", int(threads or 0),
                                  bool(resume), bool(force), bool(quiet))
    if rc == 130:
        raise KeyboardInterrupt(f"jamflow run interrupted: checkpoint written in {os.fspath(directory)}; "
                                "continue with resume=True")
    if rc != 0:
        raise RuntimeError(f"jamflow run stopped with exit code {rc} (signal {rc - 128})")
    return Run(directory)


def _thermo_dtype() -> np.dtype:
    return np.dtype([(name, np.float64) for name in _jamflow.thermo_fields()])


class Simulation:
    """One state point of sheared frictionless spheres, stepped in this process.

    The set-up (random packing, overlap relaxation, uniform-shear start), the step loop and the thermo rows are
    those of ``jamflow run``: for the same config, :meth:`thermo_csv` equals that run's ``thermo.csv`` byte for byte,
    whatever the thread count and however the steps are split between :meth:`run` calls.

    Args:
        n: number of particles (``system.n``).
        phi: volume fraction (``system.phi``).
        rate: shear rate γ̇ (``shear.rate``).
        seed: random seed of the initial packing (``system.seed``).
        dispersity: ``"mono"`` or ``"bi"`` (``system.dispersity``).
        threads: OpenMP threads while stepping (default: as many as pay at this N under thread_model.hpp's model).
        config: a TOML config file; the other arguments override it.
        settings: any other config keys, e.g. ``{"run.dt": 0.01, "run.strain": 1.0}``
            (``jamflow run --help`` lists them).
        quiet: no progress lines from the relaxation on stderr.

    Raises:
        ValueError: a bad argument or config value (the message names it).
    """

    def __init__(self, n: Optional[int] = None, phi: Optional[float] = None, rate: Optional[float] = None,
                 seed: Optional[int] = None, dispersity: Optional[str] = None, threads: Optional[int] = None, *,
                 config: Optional[PathLike] = None, settings: Optional[Mapping[str, object]] = None,
                 quiet: bool = True) -> None:
        overrides = _overrides(n=n, phi=phi, rate=rate, seed=seed, dispersity=dispersity, settings=settings)
        with _naming_arguments():
            self._sim = _jamflow.Simulation(os.fspath(config) if config is not None else "", overrides, quiet)
        self.threads = threads

    @classmethod
    def from_config(cls, path: PathLike, threads: Optional[int] = None, **kwargs: object) -> "Simulation":
        """A Simulation of the config file at ``path`` (keyword arguments as in the constructor override it)."""
        return cls(config=path, threads=threads, **kwargs)  # type: ignore[arg-type]

    @classmethod
    def from_run(cls, directory: PathLike, threads: Optional[int] = None) -> "Simulation":
        """The exact state of a run directory's newest checkpoint, with its thermo rows: stepping on continues as
        ``jamflow run --resume`` would."""
        self = cls.__new__(cls)
        self._sim = _jamflow.Simulation.from_run(os.fspath(directory))
        self.threads = threads
        return self

    # -- stepping ------------------------------------------------------------------------------------------------
    @property
    def threads(self) -> int:
        """OpenMP threads used while stepping (results do not depend on it)."""
        return self._threads

    @threads.setter
    def threads(self, value: Optional[int]) -> None:
        value = _threads(value)
        self._threads = _jamflow.useful_threads(self.size) if value is None else value

    def run(self, strain: Optional[float] = None, steps: Optional[int] = None,
            progress: Optional[Callable[[int], Optional[bool]]] = None, progress_every: int = 100) -> int:
        """Advances the simulation; returns the number of steps done.

        Give ``strain`` (shear strain units) or ``steps``; with neither, runs to the config's end (warm-up plus
        ``run.strain``). ``progress(step)`` is called every ``progress_every`` steps and after the last; returning
        ``False`` stops. The GIL is released while stepping; Ctrl-C stops at the next check (the state stays
        consistent) and raises KeyboardInterrupt.
        """
        if strain is not None and steps is not None:
            raise ValueError("give strain or steps, not both")
        if strain is not None:
            if isinstance(strain, bool) or not isinstance(strain, (int, float, np.number)) or not strain >= 0:
                raise ValueError(f"strain must be a number >= 0, not {strain!r}")
            steps = self._sim.steps_for_strain(float(strain))
        elif steps is None:
            steps = max(0, self._sim.total_steps - self._sim.step)
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ValueError(f"steps must be an integer >= 0, not {steps!r}")
        if isinstance(progress_every, bool) or not isinstance(progress_every, int) or progress_every < 1:
            raise ValueError(f"progress_every must be an integer >= 1, not {progress_every!r}")
        callback = None
        if progress is not None:
            callback = lambda step: progress(step) is not False  # noqa: E731
        _jamflow.set_threads(self._threads)
        return int(self._sim.run(int(steps), callback, progress_every))

    # -- measured quantities -------------------------------------------------------------------------------------
    def thermo(self) -> dict:
        """The last thermo row (``output.thermo_every`` of strain apart, and at the config's last step) as a dict:
        S, P, T, z and their kinetic, elastic and dashpot parts, energies and powers (thermo.csv's columns)."""
        rows = self._sim.rows()
        return {name: float(v) for name, v in zip(_jamflow.thermo_fields(), rows[-1])}

    def thermo_table(self) -> np.ndarray:
        """Every thermo row so far, as a numpy structured array with thermo.csv's column names."""
        rows = self._sim.rows()
        return np.ascontiguousarray(rows).view(_thermo_dtype()).reshape(-1)

    def thermo_csv(self) -> str:
        """The rows as ``jamflow run`` writes thermo.csv."""
        return self._sim.thermo_csv()

    # -- state (copies, in increasing particle id) -----------------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of particles N."""
        return int(self._sim.size)

    @property
    def ids(self) -> np.ndarray:
        """Particle ids (the order of every array below)."""
        return self._sim.ids()

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) positions wrapped into [0, L)³ (a copy: the engine stores x, y, z apart, re-sorted in space)."""
        return self._sim.positions()

    @property
    def velocities(self) -> np.ndarray:
        """(N, 3) fluctuation velocities v = ṙ − γ̇ (y − L/2) eₓ (a copy)."""
        return self._sim.velocities()

    @property
    def diameters(self) -> np.ndarray:
        """(N,) diameters (a copy)."""
        return self._sim.diameters()

    @property
    def box(self) -> Box:
        """The Lees–Edwards box now: L, cumulative strain γ, shear rate γ̇ (offset Δ = γL mod L)."""
        return Box(self._sim.box_length, self._sim.strain, self._sim.shear_rate)

    @property
    def step(self) -> int:
        """Steps done since the start of the state point."""
        return int(self._sim.step)

    @property
    def time(self) -> float:
        """step × dt."""
        return float(self._sim.time)

    @property
    def config(self) -> dict:
        """The resolved config, as nested dicts (the text of config.toml: :meth:`config_toml`)."""
        return tomllib.loads(self._sim.config_toml())

    def config_toml(self) -> str:
        """The resolved config as TOML text (config.toml of a run with this config)."""
        return self._sim.config_toml()

    def checkpoint(self, directory: PathLike) -> None:
        """Writes config.toml, thermo.csv and checkpoint.bin into ``directory`` (new or empty), a state that
        :meth:`from_run` and ``jamflow run --from DIRECTORY`` continue."""
        self._sim.checkpoint(os.fspath(directory))

    def __repr__(self) -> str:
        b = self.box
        return f"jamflow.Simulation(n={self.size}, L={b.length:.6g}, rate={b.rate:g}, step={self.step}, strain={b.strain:.6g})"

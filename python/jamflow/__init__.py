"""jamflow from Python: run a state point in-process, read run and study directories, analyse any frame.

    import jamflow
    sim = jamflow.Simulation(n=2000, phi=0.639, rate=1e-2, seed=1)
    sim.run(strain=0.5)
    sim.thermo()["S"]                      # shear stress of the last thermo row
    run = jamflow.run("runs/demo", n=2000, rate=1e-2)   # `jamflow run` in-process: a jamflow.Run
    run.thermo["S"], run.vacf()["C_V"], run.summary["tau"]
    jamflow.analysis.neighbor_pairs(sim.positions, sim.box, cutoff=1.0)

The engine and the analysis functions are the C++ library's own (bound with pybind11, not rewritten); see
docs/python.md. Run, Study and Box are plain Python and numpy: they also work from the source tree (python/)
without the compiled part, as scripts/figures.py uses them.
"""
from .box import Box
from .files import Run, Study

try:
    from . import _jamflow
except ImportError as _error:  # the source tree without a build: the readers only
    _missing = _error
    __version__: str = "unknown"

    def __getattr__(name: str):
        if name in ("Simulation", "run", "NumericalError", "analysis", "version", "build_info"):
            raise ImportError(f"jamflow.{name} needs the compiled part (pip install --no-build-isolation ./python): "
                              f"{_missing}")
        raise AttributeError(name)
else:
    from . import analysis
    from .simulation import NumericalError, Simulation, run

    __version__ = _jamflow.__version__

    def version() -> str:
        """The first line of ``jamflow --version`` for this build: version and commit."""
        return _jamflow.version()

    def build_info() -> str:
        """Which copy of the library this machine loaded, and its kernel (``jamflow --version``'s second line)."""
        return _jamflow.build_info()


__all__ = ["Simulation", "run", "Run", "Study", "Box", "analysis", "NumericalError", "version", "build_info", "__version__"]

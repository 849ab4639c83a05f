# jamflow.Run and jamflow.Study against the files and against the engine's own values.
import json

import h5py
import numpy as np
import pytest

import jamflow
from conftest import SMALL


def test_run_reads_every_file(cli_run):
    run = jamflow.Run(cli_run)
    expected = np.genfromtxt(cli_run / "thermo.csv", delimiter=",", names=True)
    t = run.thermo
    assert t.dtype.names == expected.dtype.names
    for name in ("step", "S", "P", "T", "z"):
        assert np.array_equal(t[name], expected[name])
    assert run.config["shear"]["rate"] == 0.1
    assert run.summary == json.loads((cli_run / "summary.json").read_text())
    assert run.vacf()["C_V"][0] == 1.0 and run.msd()["msd"][0] == 0.0
    assert run.hr().dtype.names == ("r", "H", "pair_count", "H_err")
    with pytest.raises(FileNotFoundError, match="not written by this run"):
        run._file("absent.csv")


def test_frames_with_the_lees_edwards_box(cli_run):
    run = jamflow.Run(cli_run)
    with h5py.File(cli_run / "trajectory.h5") as f:
        positions = f["particles/all/position/value"][...]
        offsets = f["observables/lees_edwards_offset/value"][...]
        edges = f["particles/all/box/edges/value"][...]
    assert run.frame_count() == len(positions) == 7
    for k, (r, v, box) in enumerate(run.frames()):
        assert np.array_equal(r, positions[k])
        assert box.offset == pytest.approx(offsets[k], abs=1e-12)
        assert np.allclose(box.edges, edges[k], atol=1e-12)
    r, v, box = run.frame(-1)
    assert np.array_equal(r, positions[-1]) and v.shape == r.shape
    with pytest.raises(ValueError, match="k must be"):
        run.frame(7)


def test_simulation_checkpoint_round_trips_through_run(tmp_path):
    s = jamflow.Simulation(settings=SMALL)
    s.run(strain=0.1)
    s.checkpoint(tmp_path / "ck")
    run = jamflow.Run(tmp_path / "ck")
    t = run.thermo
    mine = s.thermo_table()
    assert len(t) == len(mine)
    for name in ("step", "strain", "S", "P", "T"):
        assert np.allclose(t[name], mine[name], rtol=1e-11, atol=0)  # thermo.csv keeps 13 digits
    assert run.config == s.config


def test_study(tmp_path):
    import pathlib
    results = pathlib.Path(__file__).resolve().parents[2] / "results" / "paper-midscale"
    study = jamflow.Study(results)
    table = study.table
    assert len(table) == 37 and table["N"].max() == 80000 and isinstance(table["dir"][0], str)
    raw = json.loads((results / "exponents.json").read_text())
    assert study.exponent("inv_delta_S") == (raw["inv_delta_S"]["value"], raw["inv_delta_S"]["err"])
    assert study.left_out == {"ordered": [], "unfinished": 0}
    with pytest.raises(ValueError, match="no exponent"):
        study.exponent("delta")
    with pytest.raises(ValueError, match="directory"):
        jamflow.Study(tmp_path)
    with pytest.raises(ValueError, match="directory"):
        jamflow.Run(tmp_path)


def test_thermo_frame_with_or_without_pandas(cli_run):
    run = jamflow.Run(cli_run)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="python3-pandas"):
            run.thermo_frame()
        return
    df = run.thermo_frame()
    assert list(df.columns) == list(run.thermo.dtype.names)
    assert np.array_equal(df["S"].to_numpy(), run.thermo["S"])

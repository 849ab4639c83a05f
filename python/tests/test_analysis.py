# The analysis functions on numpy arrays equal the engine's own numbers on the same frame, and an independent
# numpy implementation where one is short (minimum image, pair search).
import numpy as np
import pytest

import jamflow
from jamflow import analysis
from conftest import SMALL


def numpy_min_image(d, box):
    d = d.copy()
    L = box.length
    up = d[:, 1] > L / 2
    down = d[:, 1] < -L / 2
    d[up, 1] -= L
    d[up, 0] -= box.offset
    d[down, 1] += L
    d[down, 0] += box.offset
    d[:, 0] -= L * np.round(d[:, 0] / L)
    d[:, 2] -= L * np.round(d[:, 2] / L)
    return d


def brute_force_pairs(r, box, cutoff):
    i, j = np.triu_indices(len(r), 1)
    d = numpy_min_image(r[i] - r[j], box)
    dist = np.linalg.norm(d, axis=1)
    keep = dist < cutoff
    return np.stack([i[keep], j[keep]], axis=1), dist[keep]


def test_min_image_agrees_with_the_lees_edwards_rule():
    rng = np.random.default_rng(3)
    box = analysis.Box(10.0, strain=0.37, rate=0.01)
    d = rng.uniform(-10, 10, size=(2000, 3)) * [1, 0.99, 1]
    assert np.allclose(analysis.min_image(d, box), numpy_min_image(d, box), atol=1e-12)


def test_wrap_maps_onto_the_same_lattice_point():
    rng = np.random.default_rng(5)
    box = analysis.Box(10.0, strain=0.73, rate=0.01)
    r = rng.uniform(-4, 14, size=(3000, 3))  # within one image in y (min_image shifts y once)
    w = analysis.wrap(r, box)
    assert np.all((w >= 0) & (w < box.length))
    assert np.allclose(analysis.min_image(r - w, box), 0.0, atol=1e-9)
    inside = rng.uniform(0, 10, size=(100, 3))
    assert np.array_equal(analysis.wrap(inside, box), inside)


def test_neighbor_pairs_are_exactly_the_contacts():
    s = jamflow.Simulation(settings=SMALL)
    s.run(strain=0.37)  # a thermo step, and an offset far from 0
    r, box = s.positions, s.box
    pairs, sep, dist = analysis.neighbor_pairs(r, box, 1.0)
    expected, expected_dist = brute_force_pairs(r, box, 1.0)
    assert np.array_equal(pairs, expected)
    assert np.allclose(dist, expected_dist, atol=1e-12)
    assert np.allclose(np.linalg.norm(sep, axis=1), dist, atol=1e-12)
    # the engine's own contact count at this step: z = 2 N_contacts / N
    assert s.thermo()["step"] == s.step
    assert 2 * len(pairs) / s.size == pytest.approx(s.thermo()["z"], abs=1e-12)
    # a wider cutoff, through the neighbour list, against brute force
    pairs2, _, _ = analysis.neighbor_pairs(r, box, 1.9)
    assert np.array_equal(pairs2, brute_force_pairs(r, box, 1.9)[0])


def test_order_parameters_equal_the_engines_row():
    s = jamflow.Simulation(settings=SMALL)  # step 0 carries the ordering monitor's row
    row = s.thermo()
    o = analysis.order_parameters(s.positions, s.box)
    assert o["q6"] == row["q6"] and o["layering"] == row["layering"]


def test_mobility():
    v = np.random.default_rng(1).normal(size=(1000, 3))
    m = analysis.mobility(v)
    v2 = np.sum(v * v, axis=1)
    assert np.allclose(m, np.exp(-v2 / v2.mean()), rtol=1e-12)


def test_heterogeneity_equals_the_runs_hr(cli_run):
    run = jamflow.Run(cli_run)
    warmup = run.config["run"]["warmup_strain"]
    import h5py
    with h5py.File(cli_run / "trajectory.h5") as f:
        strain = f["observables/strain/value"][...]
    measured = [frame for frame, g in zip(run.frames(), strain) if g > warmup + 1e-9]
    assert len(measured) == 5
    h = analysis.heterogeneity(measured)
    hr = run.hr()
    assert h["frames"] == 5 and len(h["r"]) == len(hr)
    ok = np.isfinite(hr["H"])
    assert np.allclose(h["H"][ok], hr["H"][ok], rtol=1e-8, atol=1e-12)
    assert np.array_equal(h["pair_count"], hr["pair_count"])


def test_bad_arrays_raise_value_error():
    box = analysis.Box(10.0)
    with pytest.raises(ValueError, match="positions"):
        analysis.neighbor_pairs(np.zeros((5, 2)), box, 1.0)
    with pytest.raises(ValueError, match="wrapped"):
        analysis.neighbor_pairs(np.full((5, 3), 11.0), box, 1.0)
    with pytest.raises(ValueError, match="cutoff"):
        analysis.neighbor_pairs(np.zeros((5, 3)), box, 0)
    with pytest.raises(ValueError, match="box"):
        analysis.min_image(np.zeros((5, 3)), 10.0)
    with pytest.raises(ValueError, match="length"):
        analysis.Box(-1.0)
    with pytest.raises(ValueError, match="frames"):
        analysis.heterogeneity([])

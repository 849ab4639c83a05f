# jamflow.Simulation against the CLI: the same thermo.csv bit for bit, checkpoints that continue exactly,
# stepping that releases the GIL and stops on Ctrl-C, and bad arguments that raise ValueError naming them.
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import jamflow
from conftest import SMALL, cli_args


def small(**kw):
    return jamflow.Simulation(settings=SMALL, **kw)


def test_thermo_csv_equals_the_cli_bit_for_bit(jamflow_bin, tmp_path):
    d = tmp_path / "cli"
    subprocess.run([jamflow_bin, "run", "-o", str(d), "--quiet", "--threads", "1", *cli_args(SMALL),
                    "--set", "output.snapshot_every=0"], check=True)
    expected = (d / "thermo.csv").read_text()
    whole = small(threads=2)
    assert whole.run() == whole.step == 350
    assert whole.thermo_csv() == expected
    split = small(threads=1)  # other thread count, steps in uneven pieces
    for steps in (1, 49, 100, 7):
        split.run(steps=steps)
    split.run()
    assert split.thermo_csv() == expected
    table = split.thermo_table()
    assert table.shape == (71,) and table.dtype.names[:4] == ("step", "time", "strain", "S")
    assert split.thermo()["S"] == table["S"][-1]
    assert split.thermo()["step"] == 350


def test_checkpoint_continues_exactly(jamflow_bin, tmp_path):
    reference = small()
    reference.run()
    first = small()
    first.run(strain=0.3)
    first.checkpoint(tmp_path / "half")
    with pytest.raises(ValueError, match="not an empty directory"):
        first.checkpoint(tmp_path / "half")  # nothing existing is overwritten
    second = jamflow.Simulation.from_run(tmp_path / "half")
    assert second.step == first.step and np.array_equal(second.positions, first.positions)
    second.run()
    assert second.thermo_csv() == reference.thermo_csv()
    # the CLI continues the same state with --from
    out = tmp_path / "continued"
    subprocess.run([jamflow_bin, "run", "-o", str(out), "--quiet", "--from", str(tmp_path / "half"),
                    "--set", "system.n=500", "--set", "shear.rate=0.1", "--set", "run.warmup_strain=0", "--set", "run.strain=0.1", "--set", "output.snapshot_every=0"],
                   check=True)
    assert jamflow.Run(out).thermo["step"][-1] == 50


def test_state_and_box():
    s = small()
    s.run(strain=0.25)
    b = s.box
    assert b.length == pytest.approx((500 * np.pi / 6 / 0.639) ** (1 / 3), rel=1e-12)
    assert b.strain == pytest.approx(0.25, rel=1e-12) and b.rate == 0.1
    assert 0 <= b.offset < b.length
    x = s.positions
    assert x.shape == (500, 3) and np.all((x >= 0) & (x < b.length))
    assert np.array_equal(s.ids, np.arange(500))
    assert s.velocities.shape == (500, 3) and np.all(s.diameters == 1.0)
    # T = ⟨|v|²⟩ of the fluctuation velocities (the thermo row of this step, a thermo step)
    v = s.velocities
    assert s.thermo()["step"] == s.step
    assert s.thermo()["T"] == pytest.approx(np.mean(np.sum(v * v, axis=1)), rel=1e-9)
    assert s.config["system"]["n"] == 500


def test_progress_callback_and_stop():
    s = small()
    seen = []
    done = s.run(steps=300, progress=lambda step: seen.append(step) or step < 200, progress_every=50)
    assert seen == [50, 100, 150, 200] and done == 200 and s.step == 200


def test_ctrl_c_stops_cleanly():
    s = small()
    with pytest.raises(KeyboardInterrupt):
        s.run(steps=300, progress=lambda step: os.kill(os.getpid(), signal.SIGINT), progress_every=10)
    assert 0 < s.step < 300
    s.run()  # the state is intact: it goes on to the end
    reference = small()
    reference.run()
    assert s.thermo_csv() == reference.thermo_csv()


def test_stepping_releases_the_gil():
    s = jamflow.Simulation(n=2000, rate=0.01, threads=1, settings={"run.warmup_strain": 0, "run.strain": 1})
    # The stepping call must last long against the 2 ms tick on any machine: time 50 steps first, then run
    # for about 0.4 s. Released, the GIL lets the main thread tick ~200 times; held, only before and after.
    start = time.monotonic()
    s.run(steps=50, progress_every=10**6)
    steps = max(400, int(50 * 0.4 / max(time.monotonic() - start, 1e-6)))
    ticks = []
    worker = threading.Thread(target=lambda: s.run(steps=steps, progress_every=10**6))
    worker.start()
    while worker.is_alive():
        ticks.append(time.monotonic())
        time.sleep(0.002)
    worker.join()
    assert s.step == 50 + steps
    assert len(ticks) >= 20, f"the main thread ticked {len(ticks)} times while the engine stepped {steps} steps"


@pytest.mark.parametrize("kwargs, name", [
    ({"n": -5}, "n"), ({"n": 2.5}, "n"), ({"phi": "dense"}, "phi"), ({"phi": 1.5}, "phi"), ({"rate": -1.0}, "rate"),
    ({"dispersity": "tri"}, "dispersity"), ({"seed": "one"}, "seed"), ({"threads": 0}, "threads"),
    ({"settings": {"run.dtt": 0.01}}, "run.dtt"),
])
def test_bad_arguments_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        jamflow.Simulation(**{"n": 500, **kwargs})


def test_bad_run_arguments():
    s = small()
    for kwargs, name in [({"strain": -1}, "strain"), ({"steps": -3}, "steps"), ({"steps": 1.5}, "steps"),
                         ({"strain": 1, "steps": 2}, "strain or steps"), ({"progress_every": 0}, "progress_every")]:
        with pytest.raises(ValueError, match=name):
            s.run(**kwargs)
    assert s.step == 0


def test_version_equals_the_cli(jamflow_bin):
    out = subprocess.run([jamflow_bin, "--version"], check=True, capture_output=True, text=True).stdout.splitlines()
    assert jamflow.version() == out[0]
    assert out[0].startswith(f"jamflow {jamflow.__version__} (commit ")


def test_help_reads_well():
    doc = jamflow.Simulation.__doc__
    for word in ("Args:", "rate", "thermo.csv", "Raises:"):
        assert word in doc
    assert "GIL" in jamflow.Simulation.run.__doc__


def test_run_writes_what_the_cli_writes(jamflow_bin, tmp_path):
    settings = dict(SMALL, **{"output.snapshot_every": 0.1})
    subprocess.run([jamflow_bin, "run", "-o", str(tmp_path / "cli"), "--quiet", "--threads", "1",
                    *cli_args(settings)], check=True)
    run = jamflow.run(tmp_path / "py", threads=2, settings=settings)
    assert isinstance(run, jamflow.Run)
    for name in ("thermo.csv", "vacf.csv", "msd.csv", "hr.csv", "config.toml"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # timing members differ (as between any two runs: docs/reliability.md)
    strip = lambda s: {k: v for k, v in s.items() if "seconds" not in k and "ns_per" not in k and k != "threads"}  # noqa: E731
    assert strip(run.summary) == strip(jamflow.Run(tmp_path / "cli").summary)
    with pytest.raises(ValueError, match="exists"):
        jamflow.run(tmp_path / "py", settings=settings)  # an existing run is never overwritten without force
    assert (tmp_path / "py" / "thermo.csv").read_bytes() == (tmp_path / "cli" / "thermo.csv").read_bytes()
    with pytest.raises(ValueError, match="rate"):
        jamflow.run(tmp_path / "bad", n=500, rate=-1.0)
    with pytest.raises(ValueError, match="rate is given twice"):
        jamflow.run(tmp_path / "bad", rate=0.2, settings=SMALL)
    assert not (tmp_path / "bad").exists()


def test_run_interrupted_then_resumed(tmp_path):
    settings = dict(SMALL, **{"system.n": 2000, "output.snapshot_every": 0, "run.strain": 2.0})
    started = time.monotonic()
    reference = jamflow.run(tmp_path / "whole", threads=1, settings=settings)
    # The interrupt lands a third of the way through the same run, however fast this machine is.
    timer = threading.Timer((time.monotonic() - started) / 3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt, match="resume=True"):
        jamflow.run(tmp_path / "cut", threads=1, settings=settings)
    timer.join()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # Python's handler is back
    jamflow.run(tmp_path / "cut", threads=1, settings=settings, resume=True)
    assert (tmp_path / "cut" / "thermo.csv").read_bytes() == (tmp_path / "whole" / "thermo.csv").read_bytes()
    assert reference.thermo["step"][-1] == 1100

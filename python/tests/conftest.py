# Shared fixtures of the package's tests: the CLI binary (JAMFLOW_BIN, set by CTest) and small runs made with it.
import os
import subprocess
from pathlib import Path

import pytest

# A small state point, as CLI overrides and as Simulation settings (N = 500, γ̇ = 0.1: 350 steps, 71 rows).
SMALL = {"system.n": 500, "shear.rate": 0.1, "run.warmup_strain": 0.2, "run.strain": 0.5}


def cli_args(settings):
    out = []
    for k, v in settings.items():
        out += ["--set", f"{k}={v}"]
    return out


@pytest.fixture(scope="session")
def jamflow_bin():
    b = os.environ.get("JAMFLOW_BIN")
    if not b or not Path(b).exists():
        pytest.fail("JAMFLOW_BIN must name the jamflow binary (CTest sets it)")
    return b


@pytest.fixture(scope="session")
def cli_run(jamflow_bin, tmp_path_factory):
    """A finished small CLI run with trajectory frames (every 0.1 strain) and hr.csv."""
    d = tmp_path_factory.mktemp("cli") / "run"
    settings = dict(SMALL, **{"output.snapshot_every": 0.1})
    subprocess.run([jamflow_bin, "run", "-o", str(d), "--quiet", "--threads", "1", *cli_args(settings)], check=True)
    return d

# docs/python.md's example runs as written (in a scratch directory, with a non-interactive matplotlib).
import os
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")


def test_the_docs_example_runs(tmp_path, capsys):
    doc = (Path(__file__).resolve().parents[2] / "docs" / "python.md").read_text()
    example = doc.split("## Example", 1)[1]
    code = re.search(r"```python\n(.*?)```", example, re.S).group(1)
    assert len(code.strip().splitlines()) <= 25
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(code, "docs/python.md", "exec"), {})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert re.search(r"S = [0-9.e-]+ ± ", out) and "contacts per particle z = " in out
    assert (tmp_path / "runs" / "py-demo" / "cv.png").stat().st_size > 1000

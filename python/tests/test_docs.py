"""docs/python.md's worked example runs as written (from the repository root)."""

import os
import re

from conftest import REPO


def test_the_worked_example_runs(capsys, tmp_path, monkeypatch):
    text = (REPO / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(REPO)
    # The picture (when matplotlib is installed) goes to the temp dir, not the repository.
    code = blocks[0].replace('"boost_loop.png"', repr(str(tmp_path / "boost_loop.png")))
    exec(compile(code, "docs/python.md", "exec"), {})
    out = capsys.readouterr().out
    assert "of the box is winning" in out and "switches" in out

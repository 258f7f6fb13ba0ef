"""docs/python.md's worked example runs as written (from the repository root): the boost
converter closed with scipy's solve_ivp as the plant, and its picture drawn with matplotlib."""

import re

import pytest

from conftest import REPO


def test_the_worked_example_runs(capsys, tmp_path, monkeypatch):
    pytest.importorskip("scipy")
    pytest.importorskip("matplotlib")
    text = (REPO / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(REPO)
    # The picture goes to the temp dir, not the repository.
    picture = tmp_path / "boost_loop.png"
    code = blocks[0].replace('"boost_loop.png"', repr(str(picture)))
    assert code != blocks[0]
    scope = {}
    exec(compile(code, "docs/python.md", "exec"), scope)
    out = capsys.readouterr().out
    assert "of the box is winning" in out and "switches" in out
    assert "every guarantee held at every sampling instant" in out
    run, ctl, ax = scope["run"], scope["ctl"], scope["ax"]
    assert run.ok and len(run.t) == 201 and (run.distance <= ctl.epsilon).all()
    assert "trajectory, mode 1" in [t.get_text() for t in ax.get_legend().get_texts()]
    from PIL import Image  # matplotlib's own dependency

    with Image.open(picture) as im:
        assert im.size[0] > 600 and im.size[1] > 400
        # Colour, not a blank page: the trajectory's red and blue are on it.
        colours = im.convert("RGB").getcolors(1 << 20)
    assert colours is not None and len(colours) > 20
    import matplotlib.pyplot as plt

    plt.close("all")

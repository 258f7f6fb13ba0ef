"""Controller.plot: the map `swc plot` draws, with matplotlib."""

import sys

import numpy as np
import pytest

import swc
from conftest import cli, read_csv, spec

mpl = pytest.importorskip("matplotlib")
mpl.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def labels(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_the_boost_map_is_the_controllers(boost, tmp_path):
    ctl = swc.synth(spec("specs/boost.sw"))
    run = swc.simulate(boost.spec, ctl, [1.54425, 5.74525], 120)
    ax = ctl.plot(trajectory=run)
    assert isinstance(ax, Axes)
    # The cells: one image, a pixel per lattice point, coloured by the allowed set as in the CSV.
    (img,) = ax.get_images()
    rgb = np.asarray(img.get_array())
    nx, ny = ctl.shape
    assert rgb.shape == (ny, nx, 3)
    _, coords, cols = read_csv(boost["boost.csv"])  # the winning points and their allowed sets
    k = np.rint((coords - ctl.lattice()[0]) / ctl.spacing).astype(int)
    allowed = np.full((ny, nx), "", dtype=object)
    allowed[k[:, 1], k[:, 0]] = cols["allowed"]
    colours = {"1": (85, 85, 85), "2": (212, 212, 212), "1|2": (150, 150, 150), "": (255, 255, 255)}
    for key, colour in colours.items():
        mask = allowed == key
        assert mask.any(), key
        assert (rgb[mask] == colour).all(), key
    assert labels(ax)[:4] == ["mode 1 only", "mode 2 only", "both modes (1 or 2)", "uncontrollable"]
    assert "safe box" in labels(ax) and "start" in labels(ax)
    assert {"trajectory, mode 1", "trajectory, mode 2"} <= set(labels(ax))
    # The axes span the lattice points' squares, and the titles are the spec's labels.
    h = ctl.spacing
    x, y = ctl.lattice()[:, 0], ctl.lattice()[:, 1]
    assert ax.get_xlim() == pytest.approx((x.min() - h / 2, x.max() + h / 2))
    assert ax.get_ylim() == pytest.approx((y.min() - h / 2, y.max() + h / 2))
    assert ax.get_xlabel() == "inductor current i_l [p.u.]"
    assert "boost: safety controller, adversarial semantics" in ax.get_title()
    # The safe box is drawn where the spec puts it: [1.3, 1.7] × [5.7, 5.8].
    boxes = [p for p in ax.patches if p.get_width() > 0]
    assert any(p.get_xy() == pytest.approx((1.3, 5.7)) and p.get_width() == pytest.approx(0.4) for p in boxes)
    # The trajectory is drawn through the run's states.
    segs = [c for c in ax.collections if hasattr(c, "get_segments") and len(c.get_segments()) == len(run.t) - 1]
    assert segs and np.allclose(segs[-1].get_segments()[0], run.x[:2])
    out = tmp_path / "boost_plot.png"
    ax.figure.savefig(out, dpi=80)
    assert out.stat().st_size > 10_000


def test_a_dwell_map_has_the_clis_panels(dwell, tmp_path):
    ctl = swc.load(dwell["dwell.bin"])
    axs = ctl.plot()
    assert isinstance(axs, list) and len(axs) == len(ctl.modes) + 1
    assert [a.get_title() for a in axs] == [
        "current mode 1, dwell time elapsed", "current mode 2, dwell time elapsed", "lazy controller"
    ]
    fig, ax = plt.subplots()
    assert ctl.plot(ax, panel="lazy controller") is ax
    assert "keep current mode" in labels(ax)
    # A loaded controller has no boxes unless its spec is given; another spec is refused.
    assert not ax.patches and "safe box" not in labels(ax)
    fig, ax = plt.subplots()
    ctl.plot(ax, panel=2, spec=dwell.spec)
    assert "avoid box" in labels(ax) and [p.get_hatch() for p in ax.patches] == ["///"]
    with pytest.raises(swc.ControllerError, match="another spec"):
        ctl.plot(ax, panel=2, spec=spec("specs/boost.sw"))
    with pytest.raises(ValueError, match="3 panels"):
        ctl.plot(ax)
    with pytest.raises(ValueError, match="no panel"):
        ctl.plot(ax, panel=5)
    with pytest.raises(ValueError, match="no panel"):
        ctl.plot(ax, panel="mode 7")


def test_a_reach_map_outlines_the_goal(reach):
    ctl = swc.load(reach["reach.bin"])
    ax = ctl.plot(spec=reach.spec)
    assert "target (0 steps)" in labels(ax) and "reach box" in labels(ax)
    goal = ctl.steps(ctl.lattice()) == 0
    dashed = [c for c in ax.collections if c.get_linestyle() and c.get_linestyle()[0][1]]
    assert dashed and len(dashed[0].get_segments()) >= 4 and goal.any()


def test_a_slice_of_a_three_dimensional_controller(tmp_path):
    ctl = swc.synth(spec("tests/cases/ok/three_dimensional.sw"))
    ax = ctl.plot(axes=("x", "z"), at={"y": 0.0})
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "z"
    assert "slice y = " in ax.get_title()
    (img,) = ax.get_images()
    assert np.asarray(img.get_array()).shape[:2] == (ctl.shape[2], ctl.shape[0])
    with pytest.raises(ValueError, match="no state variable"):
        ctl.plot(axes=("x", "w"))
    with pytest.raises(ValueError, match="two state variables"):
        ctl.plot(axes=("x",))
    with pytest.raises(ValueError, match="outside the domain"):
        ctl.plot(axes=("x", "z"), at={"y": 9.0})


def test_bad_trajectories_are_refused(boost):
    ctl = swc.load(boost["boost.bin"])
    with pytest.raises(ValueError, match="trajectory"):
        ctl.plot(trajectory=(np.zeros((5, 2)), [0, 0]))
    with pytest.raises(ValueError, match="modes are indices"):
        ctl.plot(trajectory=(np.zeros((2, 2)), [0, 5]))
    with pytest.raises(TypeError, match="Simulation or a pair"):
        ctl.plot(trajectory=42)


def test_without_matplotlib_plot_says_what_to_install(boost, monkeypatch):
    ctl = swc.load(boost["boost.bin"])
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match="pip install matplotlib"):
        ctl.plot()

"""Every query of a loaded controller against what the CLI wrote for it, state by state on the
whole lattice: the CSV table (`swc synth -o ctrl.csv`: every winning state, its allowed modes
and steps) and the closed loop (`swc simulate -o traj.csv`: the modes the refined controller
chose)."""

import numpy as np
import pytest

import swc
from conftest import cli, read_csv


def masks(ctl, allowed_column):
    """The CSV's allowed sets ("1|2") as an (N, m) bool array."""
    lut = {}
    for s in set(allowed_column):
        names = s.split("|")
        lut[s] = [name in names for name in ctl.modes]
    return np.array([lut[s] for s in allowed_column], dtype=bool).reshape(-1, len(ctl.modes))


def keys(points, h):
    """The points' lattice indices, one int64 per point, sorted (equal arrays: equal sets)."""
    k = np.rint(points / h).astype(np.int64) + (1 << 20)
    assert (k >= 0).all() and (k < (1 << 21)).all()
    weights = np.array([1 << (21 * j) for j in range(k.shape[1])], dtype=np.int64)
    return np.sort(k @ weights)


def same(a, b):
    return a.shape == b.shape and (a == b).all()


def compare_plain(ctl, csv_path):
    """A controller without dwell time against its CSV, on every lattice point."""
    _, X, cols = read_csv(csv_path)
    h = ctl.spacing
    L = ctl.lattice()
    assert L.shape == (ctl.points, len(ctl.state_names))
    W = ctl.winning(L)
    assert W.dtype == bool and W.shape == (ctl.points,)
    # The winning lattice points are exactly the CSV's rows.
    assert int(W.sum()) == len(X) == ctl.winning_states
    assert same(keys(L[W], h), keys(X, h))
    assert same(keys(ctl.winning_points(), h), keys(X, h))
    # Their allowed sets are the CSV's; every other point allows nothing.
    A = ctl.allowed(X)
    assert A.shape == (len(X), len(ctl.modes))
    assert (A == masks(ctl, cols["allowed"])).all()
    assert not ctl.allowed(L[~W]).any()
    # choose: the current mode where allowed, else the first allowed; -1 where not winning.
    expect_first = np.argmax(A, axis=1)
    for p in range(len(ctl.modes)):
        got = ctl.choose(X, p)
        expect = np.where(A[:, p], p, expect_first)
        assert (got == expect).all()
        assert (ctl.choose(L[~W], p) == -1).all()
    return X, cols


def test_boost_every_lattice_point_matches_the_csv(boost):
    ctl = swc.load(boost["boost.bin"])
    assert ctl.modes == ["1", "2"] and ctl.state_names == ["i_l", "v"]
    assert ctl.dwell_steps is None and ctl.problem == "safety"
    X, cols = compare_plain(ctl, boost["boost.csv"])
    # One state at a time gives the same answers as the array.
    for j in [0, len(X) // 3, len(X) - 1]:
        x = X[j]
        names = cols["allowed"][j].split("|")
        assert ctl.winning(x) is True
        assert ctl.allowed(list(x)) == names
        assert ctl.choose(x, "1") == ("1" if "1" in names else names[0])
    assert ctl.winning([0.0, 0.0]) is False
    assert ctl.choose([0.0, 0.0], "1") is None
    assert ctl.allowed([0.0, 0.0]) == []


def test_eta_epsilon_are_the_check_reports(boost):
    ctl = swc.load(boost["boost.bin"])
    r = swc.check(boost.spec)
    assert ctl.eta == r.eta and ctl.epsilon == r.epsilon
    assert ctl.spacing == r.lattice_spacing
    assert ctl.points == r.lattice_points


def test_a_state_stands_for_its_nearest_lattice_point(boost):
    ctl = swc.load(boost["boost.bin"])
    W = ctl.winning_points()
    h = ctl.spacing
    rng = np.random.default_rng(1)
    jitter = rng.uniform(-0.49 * h, 0.49 * h, size=W.shape)
    assert ctl.winning(W + jitter).all()
    assert (ctl.allowed(W + jitter) == ctl.allowed(W)).all()


def test_the_tree_file_defines_the_same_winning_set(boost):
    table = swc.load(boost["boost.bin"])
    tree = swc.load(boost["boost.tree.json"])
    L = table.lattice()
    assert (tree.winning(L) == table.winning(L)).all()
    # Its leaves hold one allowed mode of the table's (or the table's whole set).
    A, T = table.allowed(L), tree.allowed(L)
    assert not (T & ~A).any()
    assert (T.any(axis=1) == A.any(axis=1)).all()


def test_dwell_every_state_matches_the_csv(dwell):
    ctl = swc.load(dwell["dwell.bin"])
    N = ctl.dwell_steps
    assert N == 4
    _, X, cols = read_csv(dwell["dwell.csv"])
    mode = np.array([ctl.modes.index(m) for m in cols["current_mode"]], dtype=np.int64)
    counter = np.array(cols["counter"], dtype=np.int64)
    assert len(X) == ctl.winning_states
    expect = masks(ctl, cols["allowed"])
    # All states at once, a mode and a counter per state.
    assert (ctl.allowed(X, mode=mode, counter=counter) == expect).all()
    L = ctl.lattice()
    h = ctl.spacing
    for p in range(len(ctl.modes)):
        for i in range(N):
            rows = (mode == p) & (counter == i)
            W = ctl.winning(L, mode=p, counter=i)
            assert int(W.sum()) == int(rows.sum())
            assert same(keys(L[W], h), keys(X[rows], h))
            A = ctl.allowed(X[rows], mode=ctl.modes[p], counter=i)
            assert (A == expect[rows]).all()
            assert not ctl.allowed(L[~W], mode=p, counter=i).any()
    # The counter saturates at N − 1.
    sel = X[:5000]
    assert (ctl.allowed(sel, mode=0, counter=N + 5) == ctl.allowed(sel, mode=0, counter=N - 1)).all()
    # A dwell controller needs the current mode.
    with pytest.raises(ValueError, match="dwell time"):
        ctl.allowed(X[0])


def trajectory(path):
    header, rows = None, []
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [line.strip().split(",") for line in f]
    col = {h: j for j, h in enumerate(header)}
    return header, rows, col


def loop_modes(ctl, spec, x0, steps, tmp_path, mode=None):
    """The CLI's closed loop: per sample the symbolic state's point, mode and counter."""
    out = tmp_path / "traj.csv"
    args = ["simulate", spec, ctl_path(ctl), "--from", ",".join(repr(float(v)) for v in x0), "--steps", steps, "-o", out]
    if mode is not None:
        args += ["--mode", mode]
    cli(*args)
    header, rows, col = trajectory(out)
    n = len(ctl.state_names)
    q = np.array([[float(r[col["q_" + s]]) for s in ctl.state_names] for r in rows]).reshape(-1, n)
    modes = np.array([ctl.modes.index(r[col["mode"]]) for r in rows])
    counters = np.array([int(r[col["counter"]]) for r in rows])
    return q, modes, counters


_paths = {}


def ctl_path(ctl):
    return _paths[id(ctl)]


def loaded(path):
    ctl = swc.load(path)
    _paths[id(ctl)] = path
    return ctl


@pytest.mark.parametrize("start", range(4))
def test_choose_is_the_cli_loops_decision_with_dwell(dwell, tmp_path, start):
    ctl = loaded(dwell["dwell.bin"])
    rng = np.random.default_rng(start)
    W = ctl.winning_points()
    # The first start is one where the loop switches modes (5 times in 40 periods).
    x0 = [0.54, 1.01] if start == 0 else W[rng.integers(len(W))]
    q, modes, counters = loop_modes(ctl, dwell.spec, list(x0), 40, tmp_path)
    assert len(q) == 41
    # With a dwell time the sample's mode is the current one; the decision taken at sample k
    # (from its point, mode and counter) is the mode of sample k + 1.
    got = ctl.choose(q[:-1], modes[:-1], counter=counters[:-1])
    assert (got == modes[1:]).all()
    if start == 0:
        assert (modes[1:] != modes[:-1]).sum() >= 2


@pytest.mark.parametrize("start", range(4))
def test_choose_is_the_cli_loops_decision_without_dwell(boost, tmp_path, start):
    ctl = loaded(boost["boost.bin"])
    rng = np.random.default_rng(10 + start)
    W = ctl.winning_points()
    x0 = W[rng.integers(len(W))]
    q, modes, _ = loop_modes(ctl, boost.spec, list(x0), 40, tmp_path, mode="1")
    # Without dwell time sample k's mode is the decision at its point, the mode before current.
    previous = np.concatenate([[0], modes[:-1]])
    assert (ctl.choose(q, previous) == modes).all()
    for k in range(3):
        assert ctl.choose(q[k], int(previous[k])) == ctl.modes[modes[k]]


def test_reach_steps_match_the_csv(reach):
    ctl = swc.load(reach["reach.bin"])
    assert ctl.problem == "reach-avoid"
    X, cols = compare_plain(ctl, reach["reach.csv"])
    steps = np.array(cols["steps"], dtype=np.int64)
    assert (ctl.steps(X) == steps).all()
    assert steps.max() > 0 and (steps == 0).any()
    L = ctl.lattice()
    W = ctl.winning(L)
    assert (ctl.steps(L[~W]) == -1).all()
    j = int(np.argmax(steps))
    assert ctl.steps(X[j]) == int(steps[j])
    # The tree file carries the steps too.
    tree = swc.load(reach["reach.tree.json"])
    assert (tree.steps(X) == steps).all()


def test_safety_controller_has_no_steps(boost):
    ctl = swc.load(boost["boost.bin"])
    with pytest.raises(ValueError, match="no steps"):
        ctl.steps([1.5, 5.75])


def test_nonlinear_pendulum_matches_the_csv(pendulum):
    ctl = swc.load(pendulum["pendulum.bin"])
    compare_plain(ctl, pendulum["pendulum.csv"])


def test_bad_query_shapes_and_modes(boost):
    ctl = swc.load(boost["boost.bin"])
    with pytest.raises(ValueError, match="2 coordinates"):
        ctl.winning([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="2 coordinates"):
        ctl.winning(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="no mode"):
        ctl.choose([1.5, 5.75], "3")
    with pytest.raises(ValueError, match="3 modes for 2 states"):
        ctl.choose(np.zeros((2, 2)), [0, 1, 0])

"""to_scots (the files `swc synth -o x.scs` writes) and to_dtcontrol (the dataset dtControl's
SCOTS loader builds from them), against the CLI's SCOTS files."""

import numpy as np
import pytest

import swc
from conftest import cli, spec


def read_scs(path):
    """A SCOTS v0.2 StaticController file (docs/formats.md): the state grid's ETA, LOWER_LEFT and
    UPPER_RIGHT, N and M of #BEGIN, and the winning rows (state index, [input indices])."""
    lines = path.read_text().split("\n")
    vectors, i = {}, 0
    grid = "STATE"
    while i < len(lines):
        line = lines[i]
        if line == "#SCOTS:INPUT_SPACE":
            grid = "INPUT"
        if line.startswith("#VECTOR:"):
            count = int(lines[i + 1].split(":")[1])
            vectors[(grid, line[8:])] = [float(v) for v in lines[i + 2 : i + 2 + count]]
            i += 2 + count
            continue
        if line == "#MATRIX:DATA":
            n, m = map(int, lines[i + 1].split(":")[1].split())
            rows = []
            for row in lines[i + 2 :]:
                if row == "#END":
                    break
                v = [int(t) for t in row.split()]
                rows.append((v[0], v[1:]))
            return vectors, n, m, rows
        i += 1
    raise AssertionError(f"no #MATRIX:DATA in {path}")


@pytest.mark.parametrize("name,dwell", [("specs/boost.sw", None), ("specs/dwell.sw", 4), ("tests/cases/ok/reach_avoid.sw", None)])
def test_to_scots_writes_the_clis_files(name, dwell, tmp_path):
    cli("synth", spec(name), "-o", tmp_path / "cli.scs", "-o", tmp_path / "cli.bin")
    for ctl in (swc.synth(spec(name)), swc.load(tmp_path / "cli.bin")):
        written = ctl.to_scots(tmp_path / "py.scs")
        expect = sorted(p.name.replace("cli", "py") for p in tmp_path.glob("cli*.scs"))
        assert sorted(p.rsplit("/", 1)[-1] for p in written) == expect
        assert len(written) == (1 if dwell is None else len(ctl.modes) * dwell)
        for p in written:
            name_ = p.rsplit("/", 1)[-1]
            assert open(p, "rb").read() == (tmp_path / name_.replace("py", "cli", 1)).read_bytes()
        # save() by extension writes the same, for a loaded controller too.
        ctl.save(tmp_path / "saved.scs")
        first = sorted(tmp_path.glob("saved*.scs"))[0]
        assert first.read_bytes() == (tmp_path / first.name.replace("saved", "cli", 1)).read_bytes()


def test_to_scots_refuses_a_directory_that_does_not_exist(boost, tmp_path):
    ctl = swc.load(boost["boost.bin"])
    with pytest.raises(ValueError, match="cannot write"):
        ctl.to_scots(tmp_path / "no" / "such" / "dir.scs")


def check_dataset(d, scs, ctl):
    vectors, n, m, rows = read_scs(scs)
    eta, lower = vectors[("STATE", "ETA")], vectors[("STATE", "LOWER_LEFT")]
    assert n == ctl.points and m == len(ctl.modes)
    assert d.x.shape == (len(rows), len(ctl.state_names)) and d.y.shape == (len(rows), m)
    assert d.x_metadata["state_mapping"] == [i for i, _ in rows]
    # dtControl's coordinates: LOWER_LEFT + k·ETA per axis, k from the state index (first axis fastest).
    idx = np.array([i for i, _ in rows])
    shape = ctl.shape
    for j in range(len(shape)):
        k = idx % shape[j]
        idx = idx // shape[j]
        np.testing.assert_allclose(d.x[:, j], lower[j] + k * eta[j], rtol=0, atol=1e-9 * max(1.0, abs(lower[j])))
    # Labels: input index j (mode j) is label j + 1, padded with -1 to M columns.
    for r, (_, inputs) in enumerate(rows):
        assert list(d.y[r]) == [j + 1 for j in inputs] + [-1] * (m - len(inputs))
    assert d.x_metadata["step_size"] == eta
    assert d.x_metadata["min_outer"] == lower
    assert d.x_metadata["max_outer"] == vectors[("STATE", "UPPER_RIGHT")]
    assert d.x_metadata["min_inner"] == list(d.x.min(axis=0))
    used = sorted({j + 1 for _, inputs in rows for j in inputs})
    assert d.index_to_actual == {k: float(k) for k in used}
    assert d.y_metadata["num_rows"] == len(rows) and d.y_metadata["num_flattened"] == len(rows) * m
    x, xm, y, ym, i2a = d.as_tuple()
    assert x is d.x and y is d.y and i2a is d.index_to_actual and xm is d.x_metadata and ym is d.y_metadata


def test_to_dtcontrol_is_the_scots_files_dataset(boost, reach, tmp_path):
    for art, name in [(boost, "boost"), (reach, "reach")]:
        ctl = swc.load(art[f"{name}.bin"])
        ctl.to_scots(tmp_path / f"{name}.scs")
        d = ctl.to_dtcontrol()
        check_dataset(d, tmp_path / f"{name}.scs", ctl)
        assert d.modes == ctl.modes
        assert len(d.x) == ctl.winning_states
        # Every row's labels are the modes allowed there.
        allowed = ctl.allowed(d.x)
        assert ((d.y[:, :, None] == np.arange(1, len(ctl.modes) + 1)).any(axis=1) == allowed).all()


def test_to_dtcontrol_with_a_dwell_time_is_one_plane(dwell, tmp_path):
    ctl = swc.load(dwell["dwell.bin"])
    ctl.to_scots(tmp_path / "d.scs")
    for mode, counter in [("1", 0), ("2", 3), (1, 2)]:
        d = ctl.to_dtcontrol(mode, counter)
        name = ctl.modes[mode] if isinstance(mode, int) else mode
        check_dataset(d, tmp_path / f"d_mode{name}_i{counter}.scs", ctl)
    with pytest.raises(ValueError, match="give current_mode"):
        ctl.to_dtcontrol()
    with pytest.raises(ValueError, match="not below the dwell time"):
        ctl.to_dtcontrol("1", 4)
    with pytest.raises(ValueError, match="no mode"):
        ctl.to_dtcontrol("7", 0)


def test_to_dtcontrol_without_a_dwell_time_takes_no_mode(boost):
    with pytest.raises(ValueError, match="no dwell time"):
        swc.load(boost["boost.bin"]).to_dtcontrol("1", 0)

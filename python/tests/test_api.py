"""check, synth, save, load's errors and simulate, against the CLI."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import swc
from conftest import REPO, check_json, cli, spec


@pytest.mark.parametrize(
    "name", ["specs/boost.sw", "specs/dwell.sw", "specs/pendulum.sw", "tests/cases/ok/reach_avoid.sw", "specs/boost_cells.sw"]
)
def test_check_reports_what_check_json_prints(name):
    r = swc.check(spec(name))
    assert r.json == check_json(spec(name))
    assert r.json["ok"] is True
    if "kappa_per_mode" in r.json:
        assert r.eta == r.json["eta"] and r.epsilon == r.json["epsilon"]
        assert r.e == r.json["flow_error"]
        assert list(r.kappa_per_mode.values()) == r.json["kappa_per_mode"]
        assert r.lattice_points == r.json["lattice_points"]
        assert r.memory_estimate_bytes == r.json["memory_estimate_bytes"]


def test_check_takes_the_text_or_a_path():
    path = Path(spec("specs/dwell.sw"))
    a, b = swc.check(path), swc.check(path.read_text())
    assert a.json == b.json
    assert a.dwell_steps == 4 and a.symbolic_states == 7696008


def test_a_bad_spec_raises_the_clis_diagnostic():
    path = spec("tests/cases/time/dwell_too_short.sw")
    expect = check_json(path)["errors"]
    with pytest.raises(swc.SpecError) as info:
        swc.check(path)
    e = info.value
    assert isinstance(e, ValueError)
    assert (e.message, e.line, e.column) == (expect[0]["message"], expect[0]["line"], expect[0]["column"])
    assert e.errors == expect
    # str(e) is the diagnostic the CLI prints on stderr.
    r = cli("check", path, check=False)
    assert r.returncode == 1
    assert str(e).strip() == r.stderr.strip()


def test_a_syntax_error_in_text_has_its_line_and_column():
    text = "system s\n\nstate x\nmode a { der x = -x }\nlyapunov common quadratic { M = [[1]] \n"
    with pytest.raises(swc.SpecError) as info:
        swc.check(text)
    e = info.value
    assert e.line >= 5 and e.column >= 1
    assert "syntax error" in e.message


def test_a_missing_spec_or_controller_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        swc.check(str(tmp_path / "nothing.sw"))
    with pytest.raises(FileNotFoundError):
        swc.load(tmp_path / "nothing.bin")


def test_a_tampered_controller_raises_the_clis_message(boost, tmp_path):
    bad = tmp_path / "tampered.bin"
    shutil.copy(boost["boost.bin"], bad)
    data = bytearray(bad.read_bytes())
    data[len(data) // 2] ^= 0x40
    bad.write_bytes(bytes(data))
    with pytest.raises(swc.ControllerError) as info:
        swc.load(bad)
    r = cli("info", bad, check=False)
    assert r.returncode == 1
    assert "corrupt" in str(info.value)
    assert r.stderr.strip() == f"error: {info.value}"
    truncated = tmp_path / "short.bin"
    truncated.write_bytes(boost["boost.bin"].read_bytes()[:100])
    with pytest.raises(swc.ControllerError) as info:
        swc.load(truncated)
    assert cli("info", truncated, check=False).stderr.strip() == f"error: {info.value}"


@pytest.mark.parametrize("name", ["specs/boost.sw", "specs/dwell.sw", "tests/cases/ok/reach_avoid.sw"])
def test_synth_writes_the_clis_files(name, tmp_path):
    calls = []
    ctl = swc.synth(spec(name), progress=lambda *a: calls.append(a))
    for ext in ["bin", "csv", "tree.json"]:
        ours, theirs = tmp_path / f"py.{ext}", tmp_path / f"cli.{ext}"
        ctl.save(ours)
        cli("synth", spec(name), "-o", theirs)
        assert ours.read_bytes() == theirs.read_bytes(), ext
    again = swc.load(tmp_path / "py.bin")
    L = ctl.lattice()
    assert (again.winning(L) == ctl.winning(L)).all()
    assert all(len(c) == 4 and isinstance(c[0], str) for c in calls)


def test_synth_refuses_what_the_cli_refuses(tmp_path):
    with pytest.raises(swc.SpecError) as info:
        swc.synth(spec("specs/boost.sw"), max_memory="1K")
    r = cli("synth", spec("specs/boost.sw"), "--max-memory", "1K", "--json", "-o", tmp_path / "x.bin", check=False)
    assert r.returncode == 1
    assert info.value.message == json.loads(r.stdout)["errors"][0]["message"]
    with pytest.raises(ValueError, match="semantics"):
        swc.synth(spec("specs/boost.sw"), semantics="sometimes")


def test_a_loaded_controller_saves_bin_and_csv(boost, tmp_path):
    ctl = swc.load(boost["boost.bin"])
    ctl.save(tmp_path / "again.bin")
    assert (tmp_path / "again.bin").read_bytes() == boost["boost.bin"].read_bytes()
    ctl.save(tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == boost["boost.csv"].read_bytes()
    with pytest.raises(ValueError, match="synthesize"):
        ctl.save(tmp_path / "again.c")


def cli_trajectory(spec_path, ctl_path, x0, steps, tmp_path, *extra):
    out = tmp_path / "traj.csv"
    cli("simulate", spec_path, ctl_path, "--from", ",".join(repr(float(v)) for v in x0), "--steps", steps, "-o", out, *extra)
    return out.read_text()


@pytest.mark.parametrize("name,x0", [("dwell", [0.54, 1.01]), ("boost", [1.54425, 5.74525])])
def test_simulate_is_the_clis_closed_loop(name, x0, boost, dwell, tmp_path):
    art = {"boost": boost, "dwell": dwell}[name]
    path = art[f"{name}.bin"]
    ctl = swc.load(path)
    run = swc.simulate(art.spec, ctl, x0, 30)
    assert run.ok and run.violation is None
    assert run.x.shape == (31, 2) and run.t[-1] == 30 * ctl.tau_s
    assert (run.distance <= ctl.epsilon).all()
    assert run.csv == cli_trajectory(art.spec, path, x0, 30, tmp_path)
    assert run.guarantees["at_instants"] == swc.check(art.spec).json["guaranteed"]


def test_simulate_refuses_a_losing_start_and_another_specs_controller(boost):
    ctl = swc.load(boost["boost.bin"])
    with pytest.raises(ValueError, match="nearest winning start is"):
        swc.simulate(boost.spec, ctl, [1.55, 5.75], 5)
    with pytest.raises(swc.ControllerError, match="not this spec's controller|another spec"):
        swc.simulate(spec("specs/boost_coarse.sw"), ctl, [1.55, 5.75], 5)


def boost_flow(x, mode, dt, substeps=200):
    """The boost converter's dynamics (specs/boost.sw), integrated by RK4 in numpy."""
    xc, xl, rc, rl, r0, vs = 70.0, 3.0, 0.005, 0.05, 1.0, 1.0
    if mode == "1":
        A = np.array([[-rl / xl, 0.0], [0.0, -1 / (xc * (r0 + rc))]])
    else:
        A = np.array(
            [
                [-(rl + r0 * rc / (r0 + rc)) / xl, -r0 / (r0 + rc) / xl / 5],
                [5 * r0 / (r0 + rc) / xc, -1 / (xc * (r0 + rc))],
            ]
        )
    b = np.array([vs / xl, 0.0])
    f = lambda y: A @ y + b
    h = dt / substeps
    y = np.array(x, dtype=float)
    for _ in range(substeps):
        k1 = f(y); k2 = f(y + h / 2 * k1); k3 = f(y + h / 2 * k2); k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_simulate_closes_the_loop_around_a_python_plant(boost):
    ctl = swc.load(boost["boost.bin"])
    x0 = [1.54425, 5.74525]
    seen = []

    def plant(x, mode, dt):
        seen.append((mode, dt))
        assert isinstance(x, np.ndarray) and x.dtype == np.float64
        return boost_flow(x, mode, dt)

    ours = swc.simulate(boost.spec, ctl, x0, 20, plant=plant)
    exact = swc.simulate(boost.spec, ctl, x0, 20)
    assert ours.ok and len(seen) == 20 and all(dt == ctl.tau_s for _, dt in seen)
    assert [m for m, _ in seen] == [ctl.modes[p] for p in ours.mode[:-1]]
    assert np.abs(ours.x - exact.x).max() < 1e-9
    assert (ours.mode == exact.mode).all()


def test_a_plant_that_fails_raises_its_error(boost):
    ctl = swc.load(boost["boost.bin"])

    def plant(x, mode, dt):
        raise RuntimeError("my plant broke")

    with pytest.raises(RuntimeError, match="my plant broke"):
        swc.simulate(boost.spec, ctl, [1.54425, 5.74525], 5, plant=plant)


def test_a_plant_that_leaves_is_a_violation(boost):
    ctl = swc.load(boost["boost.bin"])
    run = swc.simulate(boost.spec, ctl, [1.54425, 5.74525], 5, plant=lambda x, m, dt: x + 1.0)
    assert not run.ok and run.violation
    assert len(run.t) < 6


def test_help_shows_the_docstrings():
    assert "refined controller" in swc.Controller.choose.__doc__
    assert "swc check" in swc.check.__doc__
    assert "GIL" in swc.synth.__doc__
    assert "tree file" in swc.load.__doc__


def test_ctrl_c_interrupts_a_long_synthesis():
    import _thread
    import threading
    import time

    # The boost converter on a lattice 64 times finer (4·10⁷ points): seconds of work.
    text = Path(spec("specs/boost.sw")).read_text().replace("4000*sqrt(2)", "32000*sqrt(2)")
    assert "32000" in text
    calls = []
    timer = threading.Timer(0.3, _thread.interrupt_main)
    t0 = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        swc.synth(text, progress=lambda *a: calls.append(a))
    waited = time.monotonic() - t0
    timer.join()
    assert waited < 1.5, waited
    assert calls and {c[0] for c in calls} <= {"check", "abstract", "solve", "audit"}

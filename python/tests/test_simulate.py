"""simulate's disturbance, noise and dense points as the CLI's --disturbance, --noise, --seed
and --dense, its report as the CLI prints it, and the loop closed around scipy's solve_ivp."""

import numpy as np
import pytest

import swc
from conftest import Artifacts, cli, spec


def cli_run(spec_path, ctl_path, x0, steps, tmp_path, *extra):
    """`swc simulate … -o traj.csv`: (stdout, the CSV, the exit code, stderr)."""
    out = tmp_path / "traj.csv"
    r = cli(
        "simulate", spec_path, ctl_path, "--from", ",".join(repr(float(v)) for v in x0),
        "--steps", steps, "-o", out, *extra, check=False,
    )
    return r.stdout, out.read_text() if out.exists() else None, r.returncode, r.stderr


@pytest.fixture(scope="session")
def drift(work):
    return Artifacts(work, spec("specs/boost_drift.sw"), ["drift.bin"])


@pytest.mark.parametrize(
    "disturbance,noise,seed",
    [(None, None, 0), ("worst", None, 0), ("zero", "zero", 0), ("random", "zero", 7), (None, "random", 3)],
)
def test_disturbance_and_noise_are_the_clis(drift, tmp_path, disturbance, noise, seed):
    ctl = swc.load(drift["drift.bin"])
    x0 = [1.5, 5.75]
    run = swc.simulate(drift.spec, ctl, x0, 60, disturbance=disturbance, noise=noise, seed=seed)
    extra = [a for k, v in [("--disturbance", disturbance), ("--noise", noise)] if v for a in (k, v)]
    out, csv, code, _ = cli_run(drift.spec, drift["drift.bin"], x0, 60, tmp_path, *extra, "--seed", seed)
    assert code == 0 and run.ok
    assert run.csv == csv
    assert run.report == out
    d = disturbance or "random"
    n = noise or "random"
    assert f"perturbed by      disturbance {d}, measurement noise {n} (seed {seed})" in run.report


def test_the_disturbance_changes_the_run(drift):
    ctl = swc.load(drift["drift.bin"])
    x0 = [1.5, 5.75]
    runs = {d: swc.simulate(drift.spec, ctl, x0, 40, disturbance=d, noise="zero") for d in ["zero", "worst", "random"]}
    assert np.abs(runs["worst"].x - runs["zero"].x).max() > 1e-6
    assert np.abs(runs["random"].x - runs["worst"].x).max() > 1e-9
    again = swc.simulate(drift.spec, ctl, x0, 40, disturbance="random", noise="zero")
    assert (again.x == runs["random"].x).all()
    assert all(r.ok for r in runs.values())


@pytest.mark.parametrize(
    "name,fixture,x0,steps,extra",
    [
        ("boost", "boost", [1.54425, 5.74525], 50, {}),
        ("dwell", "dwell", [0.54, 1.01], 30, {"mode": "2"}),
        ("reach", "reach", None, 400, {}),
        ("pendulum", "pendulum", None, 30, {"dense": 4}),
    ],
)
def test_the_report_is_what_the_cli_prints(request, tmp_path, name, fixture, x0, steps, extra):
    art = request.getfixturevalue(fixture)
    path = art[f"{name}.bin"]
    ctl = swc.load(path)
    if x0 is None:  # a winning start from the controller itself
        W = ctl.winning_points()
        x0 = W[len(W) // 3]
    run = swc.simulate(art.spec, ctl, x0, steps, **extra)
    args = []
    if "mode" in extra:
        args += ["--mode", extra["mode"]]
    if "dense" in extra:
        args += ["--dense", extra["dense"]]
    out, csv, code, _ = cli_run(art.spec, path, x0, steps, tmp_path, *args)
    assert code == 0 and run.ok
    assert run.report == out
    assert run.csv == csv
    assert run.report.startswith(f"swc simulate: {len(run.t) - 1} periods")


def test_a_broken_guarantee_ends_the_report(boost):
    ctl = swc.load(boost["boost.bin"])
    run = swc.simulate(boost.spec, ctl, [1.54425, 5.74525], 5, plant=lambda x, m, dt: x + 1.0)
    assert not run.ok
    assert run.report.splitlines()[-1] == f"a guarantee was broken: {run.violation}"
    assert "plant(x, mode, dt) from Python" in run.report


def test_bad_perturbations_are_refused(drift, boost):
    ctl = swc.load(drift["drift.bin"])
    with pytest.raises(ValueError, match="disturbance must be"):
        swc.simulate(drift.spec, ctl, [1.5, 5.75], 5, disturbance="strong")
    with pytest.raises(ValueError, match="noise must be"):
        swc.simulate(drift.spec, ctl, [1.5, 5.75], 5, noise="worst")
    with pytest.raises(ValueError, match="your model is the plant"):
        swc.simulate(drift.spec, ctl, [1.5, 5.75], 5, plant=lambda x, m, dt: x, disturbance="worst")
    with pytest.raises(ValueError, match="dense"):
        swc.simulate(drift.spec, ctl, [1.5, 5.75], 5, dense=0)
    # "zero" with a plant is what the plant run does anyway.
    b = swc.load(boost["boost.bin"])
    run = swc.simulate(boost.spec, b, [1.54425, 5.74525], 3, plant=lambda x, m, dt: x, disturbance="zero")
    assert len(run.t) >= 1


# The boost converter's matrices (specs/boost.sw), for scipy.
XC, XL, RC, RL, R0, VS = 70.0, 3.0, 0.005, 0.05, 1.0, 1.0
A = {
    "1": np.array([[-RL / XL, 0.0], [0.0, -1 / (XC * (R0 + RC))]]),
    "2": np.array(
        [[-(RL + R0 * RC / (R0 + RC)) / XL, -R0 / (R0 + RC) / XL / 5], [5 * R0 / (R0 + RC) / XC, -1 / (XC * (R0 + RC))]]
    ),
}
B = np.array([VS / XL, 0.0])


def test_the_loop_closes_around_scipys_solve_ivp(boost):
    integrate = pytest.importorskip("scipy.integrate")
    ctl = swc.load(boost["boost.bin"])
    x0 = [1.54425, 5.74525]
    calls = []

    def plant(x, mode, dt):
        calls.append(mode)
        sol = integrate.solve_ivp(lambda t, y: A[mode] @ y + B, (0.0, dt), x, rtol=1e-11, atol=1e-13)
        assert sol.success
        return sol.y[:, -1]

    ours = swc.simulate(boost.spec, ctl, x0, 150, plant=plant)
    exact = swc.simulate(boost.spec, ctl, x0, 150)
    assert ours.ok, ours.violation
    assert len(calls) == 150 and set(calls) == {"1", "2"}
    # solve_ivp agrees with the exact flow the CLI uses, and so do the decisions.
    assert np.abs(ours.x - exact.x).max() < 1e-8
    assert (ours.mode == exact.mode).all()
    assert (ours.distance <= ctl.epsilon).all()
    # A plant that drifts off (here: a supply 20 % low) is caught as a broken guarantee.
    low = swc.simulate(
        boost.spec, ctl, x0, 300,
        plant=lambda x, m, dt: integrate.solve_ivp(lambda t, y: A[m] @ y + 0.8 * B, (0, dt), x).y[:, -1],
    )
    assert not low.ok and "period" in low.violation

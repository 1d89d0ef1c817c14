"""The Python package against the physrc CLI and against ground truth:
the delay line's outputs are the shifted input, the arm's simulation and
an analysis of the same arrays equal the CLI's, and a scenario run loads."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import physrc

BIN = Path(physrc._physrc.build_plugin_dir()) / "physrc"


def cli(*args):
    return subprocess.run([str(BIN), *map(str, args)], check=True, capture_output=True, text=True)


def test_version_is_the_hosts():
    assert physrc.__version__ == cli("--version").stdout.split()[-1]


def test_delay_line_outputs_are_the_shifted_input_exactly():
    u = np.random.default_rng(1).uniform(0, 1, 20)
    out = physrc.Component("delay-line", taps=3).simulate({"u": u}, step=1.0)
    y = out["y"]
    assert y.shape == (21, 3)
    assert np.all(y[0] == 0)
    for k in range(20):
        for j in range(3):
            expect = u[k - j] if k - j >= 0 else 0.0
            assert y[k + 1, j] == expect
    assert np.array_equal(out["time"], np.arange(21.0))


def test_arm_simulation_equals_physrc_simulate(tmp_path):
    rng = np.random.default_rng(2)
    p = rng.uniform(0, 2e5, (10, 9))
    got = physrc.Component("cc-arm").simulate({"pressure": p}, step=0.05)
    table = tmp_path / "in.csv"
    with open(table, "w") as f:
        f.write("time," + ",".join(f"pressure[{i}]" for i in range(9)) + "\n")
        for k in range(10):
            f.write(repr(k * 0.05) + "," + ",".join(repr(float(v)) for v in p[k]) + "\n")
    out = tmp_path / "out.csv"
    cli("simulate", "cc-arm", "--input", table, "--stop-time", repr(0.5), "--step", "0.05", "--output", out)
    want = np.genfromtxt(out, delimiter=",", skip_header=1)
    tip = got["tip"]
    assert tip.shape[0] == 11 and np.all(np.isfinite(tip))
    header = out.read_text().splitlines()[0].split(",")
    columns = [header.index(f"tip[{i}]") for i in range(tip.shape[1])]
    np.testing.assert_allclose(tip, want[:, columns], rtol=1e-12, atol=1e-15)
    assert np.abs(tip - tip[0]).max() > 1e-4  # the arm moved


def leaky_tanh(steps, n=8, seed=5):
    rng = np.random.default_rng(seed)
    w = rng.uniform(-0.3, 0.3, (n, n))
    w_in = rng.uniform(-1, 1, n)
    u = rng.uniform(0, 1, steps)
    x = np.zeros(n)
    rows = []
    for uk in u:
        x = 0.3 * x + 0.7 * np.tanh(w @ x + w_in * (uk - 0.5))
        rows.append(x.copy())
    return u, np.array(rows)


def test_analyse_equals_the_cli_on_the_same_file(tmp_path):
    u, x = leaky_tanh(1500)
    csv = tmp_path / "rec.csv"
    with open(csv, "w") as f:
        f.write("u," + ",".join(f"x{i}" for i in range(x.shape[1])) + "\n")
        for uk, row in zip(u, x):
            f.write(repr(float(uk)) + "," + ",".join(repr(float(v)) for v in row) + "\n")
    out = tmp_path / "cli"
    cli("analyse", csv, "--input", "u", "--nodes", "x*", "--washout", 100, "--train", 700,
        "--eval", 700, "--lambda", "1e-7", "--output", out, "--quiet")
    want = physrc.load(out)
    got = physrc.analyse(u, x, washout=100, train=700, eval=700, readout=1e-7)
    for name in ["NARMA2", "NARMA5", "NARMA10"]:
        a, b = got.nmse(name), want.nmse(name)
        assert abs(a - b) <= 1e-12 * abs(b), (name, a, b)
    np.testing.assert_allclose(got.capacity(), want.capacity(), rtol=1e-12, atol=0)
    assert got.capacity()[0] > 1.0
    assert len(got.summary) > 0


def test_run_and_load(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text("""seed = 4
[model]
plugin = "esn"
parameters = { n = 10, seed = 1 }
[input]
plugin = "random-input"
[drive]
inputs = ["u"]
amplitude = 1.0
offset = -0.5
[timing]
tau = 1.0
samples_per_step = 1
[readout]
nodes = ["x"]
lambda = 1e-6
[phases]
washout = 20
train = 200
eval = 200
[sweep]
trials = 2
[[task]]
plugin = "narma"
outputs = ["NARMA2"]
""")
    result = physrc.run(scenario, jobs=1, output=tmp_path / "out", quiet=True)
    assert [r["trial"] for r in result.records] == [0, 1]
    again = physrc.load(tmp_path / "out")
    assert again.nmse("NARMA2", trial=1) == result.nmse("NARMA2", trial=1)
    log = [json.loads(l) for l in (tmp_path / "out" / "trials.jsonl").read_text().splitlines()]
    assert {r["status"] for r in log} == {"ok"}


def test_bad_input_raises_with_physrcs_message():
    with pytest.raises(RuntimeError, match=r"recording\.npz: 10 rows hold 10 steps .* fewer than"):
        physrc.analyse(np.zeros(10), np.zeros((10, 2)), washout=5, train=50, eval=50)
    with pytest.raises(RuntimeError, match=r"column `nodes\[0\]`, row 3: the value is NaN"):
        x = np.ones((200, 2))
        x[2, 0] = np.nan
        physrc.analyse(np.zeros(200), x, washout=5, train=50, eval=50)
    with pytest.raises(ValueError, match="no-such-body"):
        physrc.Component("no-such-body")


def test_reservoirpy_model_matches_physrcs_readout_on_narma2(tmp_path):
    pytest.importorskip("reservoirpy")
    from reservoirpy.nodes import Ridge

    from physrc.reservoirpy import PhysicalReservoir

    washout, train, eval_ = 100, 800, 600
    scenario = tmp_path / "esn.toml"
    scenario.write_text(f"""seed = 8
[model]
plugin = "esn"
parameters = {{ n = 30, spectral_radius = 0.9, input_scaling = 1.0, leak = 1.0, seed = 4 }}
[input]
plugin = "random-input"
[drive]
inputs = ["u"]
amplitude = 1.0
weights = [1.0]
offset = -0.5
[timing]
tau = 1.0
samples_per_step = 1
[readout]
nodes = ["x"]
lambda = 1e-9
[phases]
washout = {washout}
train = {train}
eval = {eval_}
[[task]]
plugin = "narma"
outputs = ["NARMA2"]
[dump]
csv = true
""")
    result = physrc.run(scenario, output=tmp_path / "out", quiet=True)
    dump = np.genfromtxt(tmp_path / "out" / "dumps" / "base_trial0.csv", delimiter=",", names=True,
                         dtype=None, encoding="utf-8")
    u, y = dump["u"], dump["NARMA2"]
    # The body sees offset + w·u with w = 1: the input layer physrc applied.
    x = (u - 0.5).reshape(-1, 1)
    body = PhysicalReservoir("esn", inputs=["u"], nodes=["x"], n=30, spectral_radius=0.9,
                             input_scaling=1.0, leak=1.0, seed=4)
    model = body >> Ridge(ridge=1e-9)
    end = washout + train
    model.fit(x[:end], y[:end].reshape(-1, 1), warmup=washout)
    out = model.run(x[end:]).ravel()
    target = y[end:]
    nmse = np.sum((out - target) ** 2) / np.sum(target ** 2)
    want = result.nmse("NARMA2")
    assert abs(nmse - want) <= 0.01 * want, (nmse, want)
    print(f"ReservoirPy NARMA2 NMSE {nmse!r}, physrc {want!r}")
    # The body is the same: from a reset its states are physrc's dumped nodes.
    body.reset()
    states = body.run(x[:50])
    nodes = np.column_stack([dump[f"x_{i}"] for i in range(30)])[:50]
    np.testing.assert_allclose(states, nodes, rtol=1e-12, atol=1e-15)

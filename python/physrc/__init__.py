"""physrc from Python: simulate a component, analyse arrays, run scenarios.

Every number comes from physrc itself: this module only moves numpy arrays
to and from the files physrc's commands read and write (a temporary folder
per call), and runs those commands in-process through the native module
(docs/python.md).
"""

import csv
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import _physrc

__version__ = _physrc.__version__

# The plugins come from this source tree's `cargo build --release` unless
# the user points PHYSRC_PLUGIN_PATH elsewhere.
os.environ.setdefault("PHYSRC_PLUGIN_PATH", _physrc.build_plugin_dir())

__all__ = ["Component", "Result", "Run", "analyse", "command", "load", "run"]


def command(*args, echo=True):
    """Run ``physrc ARGS...`` in this process; raise RuntimeError on failure.
    ``echo=False`` discards what the command prints on standard output (its
    tables), keeping standard error (progress, warnings)."""
    args = [str(a) for a in args]
    if echo:
        ok = _physrc.command(args)
    else:
        # The native code writes to file descriptor 1 itself, so point that
        # descriptor (not just sys.stdout) at /dev/null for the call.
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
                try:
                    ok = _physrc.command(args)
                finally:
                    os.dup2(saved, 1)
        finally:
            os.close(saved)
    if not ok:
        raise RuntimeError("physrc " + " ".join(args) + " failed")


def _columns_to_arrays(header, rows):
    """CSV columns as arrays: ``name[i]`` columns joined into one 2-D array."""
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    out, groups = {}, {}
    for j, name in enumerate(header):
        if name.endswith("]") and "[" in name:
            base, index = name[:-1].split("[", 1)
            groups.setdefault(base, []).append((int(index), j))
        else:
            out[name] = data[:, j]
    for base, cols in groups.items():
        cols.sort()
        out[base] = data[:, [j for _, j in cols]]
    return out


def _read_csv(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader]
    return header, rows


class Component:
    """A physrc component (plugin id, library path or FMU) with parameters.

    ``Component("delay-line", taps=3).simulate({"u": u}, step=1.0)["y"]``
    """

    def __init__(self, plugin, **parameters):
        self.plugin = str(plugin)
        self.parameters = parameters
        self._variables = json.loads(_physrc.variables(self.plugin))
        self._sets = []
        for name, value in parameters.items():
            if isinstance(value, (list, tuple, np.ndarray)):
                self._sets += [f"{name}[{i}]={v!r}" for i, v in enumerate(np.asarray(value).tolist())]
            else:
                self._sets.append(f"{name}={value!r}" if isinstance(value, float) else f"{name}={value}")

    @property
    def variables(self):
        """The variable table: a list of dicts (name, type, causality, length, ...)."""
        return self._variables

    def simulate(self, inputs, step, stop_time=None):
        """Drive the component with ``inputs`` (name -> array, one value per
        step, held for the step as in ``physrc simulate``) and return its
        outputs by name, rows as the CLI writes them: the state at t = 0,
        then after each step. An array output is a 2-D array (rows x length).
        """
        inputs = {k: np.asarray(v, dtype=float) for k, v in (inputs or {}).items()}
        lengths = {len(v) for v in inputs.values()}
        if len(lengths) > 1:
            raise ValueError(f"inputs have different lengths: {sorted(lengths)}")
        steps = lengths.pop() if lengths else None
        if stop_time is None:
            if steps is None:
                raise ValueError("give stop_time when there are no inputs")
            stop_time = steps * step
        with tempfile.TemporaryDirectory(prefix="physrc-") as tmp:
            args = ["simulate", self.plugin]
            for s in self._sets:
                args += ["--set", s]
            if inputs:
                header, columns = ["time"], []
                for name, values in inputs.items():
                    if values.ndim == 2:
                        for i in range(values.shape[1]):
                            header.append(f"{name}[{i}]")
                            columns.append(values[:, i])
                    else:
                        header.append(name)
                        columns.append(values)
                table = Path(tmp) / "inputs.csv"
                with open(table, "w", newline="") as f:
                    w = csv.writer(f)
                    w.writerow(header)
                    for k in range(steps):
                        w.writerow([repr(k * float(step))] + [repr(float(c[k])) for c in columns])
                args += ["--input", table]
            out = Path(tmp) / "outputs.csv"
            args += ["--stop-time", repr(float(stop_time)), "--step", repr(float(step)), "--output", out]
            command(*args)
            header, rows = _read_csv(out)
        return _columns_to_arrays(header, rows)


class Result:
    """A finished analysis or run: its output folder, trial records and summary."""

    def __init__(self, folder):
        self.folder = Path(folder)
        with open(self.folder / "trials.jsonl") as f:
            self.records = sorted(
                (json.loads(line) for line in f if line.strip()),
                key=lambda r: (r["point_index"], r["trial"]),
            )
        summary = self.folder / "summary.csv"
        self._summary_path = summary if summary.exists() else None

    @property
    def summary(self):
        """summary.csv as a pandas DataFrame (pandas installed) or a list of dicts."""
        if self._summary_path is None:
            return None
        try:
            import pandas

            return pandas.read_csv(self._summary_path)
        except ImportError:
            with open(self._summary_path, newline="") as f:
                return list(csv.DictReader(f))

    def nmse(self, target, trial=0):
        """The readout's eval-phase NMSE (the paper's) of ``target`` in ``trial``."""
        for t in self.records[trial]["targets"]:
            if t["name"] == target:
                return t["readout"]["nmse_paper"]
        raise KeyError(target)

    def capacity(self, task="legendre", trial=0):
        """C_1, C_2, ... of a capacity task in ``trial``, as an array."""
        for c in self.records[trial]["capacities"]:
            if c["task"] == task:
                return np.array(c["capacity"])
        raise KeyError(task)

    def __repr__(self):
        return f"physrc.Result({str(self.folder)!r}, {len(self.records)} trial(s))"


Run = Result


def load(folder):
    """The results in an output folder of ``physrc run`` or ``physrc analyse``."""
    return Result(folder)


def analyse(u, nodes, washout, train, eval, tasks=("narma", "legendre"), capacity=None,
            readout="auto", scenario=None, output=None, samples_per_step=1, echo=False):
    """Analyse a recording given as arrays, exactly as ``physrc analyse``
    analyses a file: ``u`` of length K (K * samples_per_step node rows),
    ``nodes`` of shape (rows, N). ``readout`` is a ridge lambda or "auto";
    ``capacity`` a dict of ``[capacity]`` keys (e.g. ``{"max_degree": 3}``);
    ``scenario`` a tasks file used instead of ``tasks``; ``echo`` prints
    the CLI's score tables. Returns a Result.
    """
    u = np.asarray(u, dtype=float).ravel()
    nodes = np.asarray(nodes, dtype=float)
    if nodes.ndim == 1:
        nodes = nodes[:, None]
    s = int(samples_per_step)
    work = tempfile.mkdtemp(prefix="physrc-analyse-")
    recording = Path(work) / "recording.npz"
    np.savez(recording, u=np.repeat(u, s), nodes=nodes)
    if scenario is None:
        lines = ["seed = 1"]
        for task in tasks:
            lines.append("[[task]]")
            lines.append(f'plugin = "{task}"')
            if task == "legendre":
                lines.append("capacity = { degrees = 10, delays = 51 }")
        if capacity:
            lines.append("[capacity]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in capacity.items()]
        scenario = Path(work) / "tasks.toml"
        scenario.write_text("\n".join(lines) + "\n")
    out = Path(output) if output is not None else Path(work) / "out"
    command("analyse", recording, "--input", "u", "--nodes", "nodes",
            "--samples-per-step", s, "--washout", int(washout), "--train", int(train),
            "--eval", int(eval), "--lambda", readout if readout == "auto" else repr(float(readout)),
            "--scenario", scenario, "--output", out, "--quiet", "--force", echo=echo)
    return Result(out)


def run(scenario_path, jobs=None, output=None, quiet=False):
    """``physrc run SCENARIO``: progress on stderr and the score tables on
    stdout unless quiet; returns a Run."""
    args = ["run", scenario_path]
    if jobs is not None:
        args += ["--jobs", int(jobs)]
    if output is not None:
        args += ["--output", output]
    if quiet:
        args.append("--quiet")
    command(*args, echo=not quiet)
    return Result(output if output is not None else _physrc.output_dir(str(scenario_path)))

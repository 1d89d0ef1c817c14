"""A physrc body as a ReservoirPy node: ``PhysicalReservoir("esn") >> Ridge()``.

Running the node steps the body (through ``physrc simulate``, so the
physics is physrc's plugin's, not a copy) with one input row per step and
returns the outputs read after each step as the node's states. The body
keeps its state between calls the way ReservoirPy nodes do: the node
remembers every input since the last reset and a call replays them before
the new ones, so ``fit`` on the training steps and ``run`` on the following
ones continue one trajectory (each call costs a simulation from t = 0).
"""

import numpy as np
from reservoirpy import Node

from . import Component


class PhysicalReservoir(Node):
    """``plugin`` with ``parameters``; ``inputs`` names the body inputs the
    input columns drive (in order), ``nodes`` the outputs read (default:
    every output); ``step`` is the hold time of one input row."""

    def __init__(self, plugin, inputs=("u",), nodes=None, step=1.0, name=None, **parameters):
        self.component = Component(plugin, **parameters)
        self.inputs = list(inputs)
        self.nodes = None if nodes is None else list(nodes)
        self.time_step = float(step)
        self.name = name
        self.state = {}
        self._history = np.zeros((0, len(self.inputs)))

    def _features(self, outputs):
        names = self.nodes or [k for k in outputs if k != "time"]
        columns = [np.asarray(outputs[n]).reshape(len(outputs["time"]), -1) for n in names]
        return np.hstack(columns)

    def _simulate(self, history):
        inputs = {name: history[:, j] for j, name in enumerate(self.inputs)}
        # Row 0 is the state at t = 0; row k + 1 the state after input row k.
        return self._features(self.component.simulate(inputs, step=self.time_step))[1:]

    def initialize(self, x, y=None):
        self._set_input_dim(x)
        if self.input_dim != len(self.inputs):
            raise ValueError(
                f"{self.input_dim} input column(s) for the {len(self.inputs)} body input(s) {self.inputs}"
            )
        probe = self._simulate(np.zeros((1, len(self.inputs))))
        self.output_dim = probe.shape[1]
        self.state = {"out": np.zeros((self.output_dim,))}
        self._history = np.zeros((0, len(self.inputs)))
        self.initialized = True

    def reset(self):
        self._history = np.zeros((0, len(self.inputs)))
        return super().reset()

    def _run(self, state, x):
        x = np.asarray(x, dtype=float).reshape(-1, len(self.inputs))
        history = np.vstack([self._history, x])
        states = self._simulate(history)[-len(x):]
        self._history = history
        return {"out": states[-1]}, states

    def _step(self, state, x):
        new_state, _ = self._run(state, np.asarray(x).reshape(1, -1))
        return new_state

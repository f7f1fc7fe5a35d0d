"""Stand-ins for rlbench.demo.Demo and rlbench.backend.observation.Observation.

Importing this module registers `rlbench`, `rlbench.demo`, `rlbench.backend` and
`rlbench.backend.observation` in sys.modules, so pickles of RLBench demos load (and can be
written) without RLBench installed. The classes are plain: pickle restores their __dict__.
"""

import sys
import types


class Demo:
    """rlbench.demo.Demo: `_observations`, `random_seed`, `num_reset_attempts`."""

    def __len__(self):
        return len(self._observations)


class Observation:
    """rlbench.backend.observation.Observation: NumPy arrays, floats, None and `misc`."""


def _install():
    modules = {}
    for name in ("rlbench", "rlbench.demo", "rlbench.backend", "rlbench.backend.observation"):
        modules[name] = sys.modules.get(name) or types.ModuleType(name)
    Demo.__module__ = "rlbench.demo"
    Observation.__module__ = "rlbench.backend.observation"
    modules["rlbench.demo"].Demo = Demo
    modules["rlbench.backend.observation"].Observation = Observation
    modules["rlbench"].demo = modules["rlbench.demo"]
    modules["rlbench"].backend = modules["rlbench.backend"]
    modules["rlbench.backend"].observation = modules["rlbench.backend.observation"]
    sys.modules.update(modules)


_install()

"""Loads an RLBench-style low_dim_obs.pkl with stand-in classes and checks its structure.

Usage: python3 check_demo_pickle.py FILE EXPECTED_OBSERVATIONS
Prints "ok" and exits 0, or prints what failed and exits 1.
"""

import pickle
import sys

import numpy as np

from rlbench_standins import Demo, Observation


def problems(demo, expected):
    if not isinstance(demo, Demo):
        yield f"top level is {type(demo)!r}, not rlbench.demo.Demo"
        return
    obs = getattr(demo, "_observations", None)
    if not isinstance(obs, list):
        yield f"_observations is {type(obs)!r}, not a list"
        return
    if len(obs) != expected:
        yield f"{len(obs)} observations, expected {expected}"
    for i, o in enumerate(obs):
        if not isinstance(o, Observation):
            yield f"observation {i} is {type(o)!r}"
            continue
        for field, shape in (("gripper_pose", (7,)), ("joint_positions", (7,))):
            a = getattr(o, field, None)
            if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == shape):
                yield f"observation {i}: {field} is {a!r}, not a float64 array of shape {shape}"
        misc = getattr(o, "misc", None)
        if not isinstance(misc, dict):
            yield f"observation {i}: misc is {type(misc)!r}, not a dict"
        else:
            k = misc.get("front_camera_intrinsics")
            if not (isinstance(k, np.ndarray) and k.shape == (3, 3)):
                yield f"observation {i}: misc['front_camera_intrinsics'] is {k!r}"
        g = getattr(o, "gripper_open", None)
        if not isinstance(g, float):
            yield f"observation {i}: gripper_open is {g!r}, not a float"


def main():
    path, expected = sys.argv[1], int(sys.argv[2])
    with open(path, "rb") as f:
        demo = pickle.load(f)
    found = list(problems(demo, expected))
    if found:
        print("\n".join(found))
        sys.exit(1)
    print("ok")


if __name__ == "__main__":
    main()

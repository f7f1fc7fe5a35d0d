"""Writes an RLBench-style low_dim_obs.pkl the way RLBench does (pickle of a Demo).

Usage: python3 make_demo_pickle.py OUT OBSERVATIONS PROTOCOL
Observation i has gripper_pose = i + 0.1 * arange(7), joint_positions = -i - 0.1 * arange(7),
gripper_matrix = i + arange(16).reshape(4, 4), misc front_camera_intrinsics = i + eye(3),
gripper_open = float(i % 2), ignore_collisions = np.array(1.0) and camera images None, so the
reader's test can check values.
"""

import pickle
import sys

import numpy as np

from rlbench_standins import Demo, Observation

CAMERAS = ("left_shoulder", "right_shoulder", "overhead", "wrist", "front")


def observation(i):
    o = Observation()
    for cam in CAMERAS:
        for kind in ("rgb", "depth", "mask", "point_cloud"):
            setattr(o, f"{cam}_{kind}", None)
    o.joint_velocities = np.linspace(0.0, 1.0, 7)
    o.joint_positions = -i - 0.1 * np.arange(7)
    o.joint_forces = np.ones(7)
    o.gripper_open = float(i % 2)
    o.gripper_pose = i + 0.1 * np.arange(7)
    o.gripper_matrix = i + np.arange(16, dtype=np.float64).reshape(4, 4)
    o.gripper_joint_positions = np.array([0.04, 0.04])
    o.gripper_touch_forces = np.zeros(6)
    o.task_low_dim_state = np.arange(9, dtype=np.float64).reshape(3, 3).T  # Fortran order
    o.ignore_collisions = np.array(1.0)
    o.misc = {}
    for cam in CAMERAS:
        o.misc[f"{cam}_camera_extrinsics"] = np.eye(4)
        o.misc[f"{cam}_camera_intrinsics"] = i + np.eye(3)
        o.misc[f"{cam}_camera_near"] = 0.01
        o.misc[f"{cam}_camera_far"] = np.float64(4.5)
    o.misc["keypoint_idxs"] = np.array([3, 7], dtype=np.int64)
    return o


def main():
    out, n, protocol = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    np.random.seed(7)
    demo = Demo()
    demo._observations = [observation(i) for i in range(n)]
    demo.random_seed = np.random.get_state()
    demo.num_reset_attempts = 1
    with open(out, "wb") as f:
        pickle.dump(demo, f, protocol=protocol)


if __name__ == "__main__":
    main()

"""One label per grasp: the hand's yaw reduced by the symmetries that leave
the task unchanged (docs/training.md, "The yaw labels").

The world's gripper is symmetric under a half turn about the hand's z axis
(two equal fingers, world/world_sim.h's grasp rule), and every generated
action object is symmetric about its vertical axis: boxes under a half
turn, square boxes under a quarter turn, cylinders and cups under any turn
(world/scene.h's pose_error measures success modulo that symmetry). The
expert picks one of the equivalent hand yaws by the cost of its joint
motion, and ties fall to the first candidate in an order that depends on
the object's random yaw, so the label is ambiguous for the policy: the same
scene may be labelled yaw or yaw + pi.

The canonical label is the equivalent hand yaw closest to the *bearing* of
the TCP from the robot base (atan2(y, x - base_x) in the world frame). A
top-down hand with its yaw at the bearing has joint 7 at its ready value,
so the representative within +-pi/(2 n) ... +-pi/2 of it keeps joint 7
well inside its range (the arm's other joints do not change under a turn
about the hand's own axis). Turning a keypose about the hand's z axis
moves neither the TCP nor the opening, so positions and openness are
unchanged; the quaternion is recomputed, w >= 0 as the world writes it.

Cylinders and cups take the bearing itself: any hand yaw grasps them the
same way. This changes where the hand's sides point, not only which finger
is which; the demo's collision check still checks every chunk.
"""

from __future__ import annotations

import json
import math
import os
import numpy as np

ROBOT_BASE_X = -0.30  # world/scene.cpp's robot_base_pose(): (-0.30, 0, table height)
CONTINUOUS = 0        # symmetry order of an object that any turn leaves unchanged


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) xyzw -> (..., 3, 3), normalising first."""
    q = np.asarray(q, np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """(3, 3) -> xyzw with w >= 0 (x >= 0 when w = 0), as world/expert.cpp writes it."""
    m = np.asarray(r, np.float64)
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-300))
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    if q[3] < -1e-12 or (abs(q[3]) <= 1e-12 and q[0] < 0):
        q = -q
    return q


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def hand_yaw(r: np.ndarray) -> float:
    """World yaw of the hand's x axis (a top-down hand: x in the table plane)."""
    return math.atan2(r[1, 0], r[0, 0])


def bearing(position) -> float:
    return math.atan2(float(position[1]), float(position[0]) - ROBOT_BASE_X)


def wrap(a: float, period: float = 2 * math.pi) -> float:
    """a reduced to [-period/2, period/2)."""
    return (a + 0.5 * period) % period - 0.5 * period


def canonical_turn(r: np.ndarray, position, order: int) -> float:
    """The turn about the hand's own z axis that brings it to the canonical yaw.

    order: 2 (a half turn: the fingers, a box), 4 (a square box) or
    CONTINUOUS. The hand's z must point down (top-down keyposes), else 0.
    """
    if r[2, 2] > -0.5:   # not a top-down hand: no symmetry claimed
        return 0.0
    # With z down, a turn by +a about the hand's z turns its x by -a in the
    # world: turning by delta brings the yaw onto the bearing, by delta less
    # its residue modulo the symmetry period to the nearest equivalent yaw.
    delta = wrap(hand_yaw(r) - bearing(position))
    if order == CONTINUOUS:
        return delta
    return delta - wrap(delta, 2 * math.pi / order)


def canonical_rows(rows: np.ndarray, order: int) -> np.ndarray:
    """Keypose / gripper-state rows (x y z qx qy qz qw openness) with canonical yaws."""
    out = np.array(rows, np.float64, copy=True)
    for i in range(out.shape[0]):
        r = quat_to_matrix(out[i, 3:7])
        a = canonical_turn(r, out[i, :3], order)
        if a != 0.0:
            out[i, 3:7] = matrix_to_quat(r @ rot_z(a))
    return out.astype(np.asarray(rows).dtype)


def symmetry_order(episode_json: dict) -> int:
    """The hand-yaw symmetry of the episode's grasp (2, 4 or CONTINUOUS)."""
    act = [o for o in episode_json.get("objects", []) if o.get("role") == "action"]
    if len(act) != 1:
        raise ValueError("episode.json: expected exactly one object with role 'action', "
                         f"got {len(act)}")
    o = act[0]
    if o["shape"] in ("cylinder", "cup"):
        return CONTINUOUS
    if o["shape"] == "box":
        # world/scene_generator.cpp: a square footprint (|a - b| < 1e-9) is 4-fold.
        return 4 if abs(float(o["dims"][0]) - float(o["dims"][1])) < 1e-9 else 2
    raise ValueError(f"episode.json: action object shape '{o['shape']}' is not one of "
                     "box, cylinder, cup")


def read_symmetry_order(episode_dir: str) -> int:
    p = os.path.join(episode_dir, "episode.json")
    if not os.path.isfile(p):
        raise FileNotFoundError(f"{p}: missing (canonical yaw labels need the action object's shape)")
    with open(p) as f:
        return symmetry_order(json.load(f))


def _pose(row) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = quat_to_matrix(np.asarray(row[3:7], np.float64))
    t[:3, 3] = np.asarray(row[:3], np.float64)
    return t


def consistent_motion(t_obj_origin: np.ndarray, grasp_old, grasp_new, place_old, place_new) -> np.ndarray:
    """T_obj (origin convention) composed with the object's own turn that the
    canonical labels imply: grasping at grasp_new and placing at place_new
    moves the object by T * G (Rz(d_place - d_grasp)) G^-1, an equivalent
    pose of a symmetric object. Identity composition when nothing turned."""
    g_old, g_new, p_old, p_new = (_pose(x) for x in (grasp_old, grasp_new, place_old, place_new))
    a = np.linalg.inv(g_old) @ g_new    # Rz(d_grasp) about the hand's z
    b = np.linalg.inv(p_old) @ p_new    # Rz(d_place)
    turn = g_old @ b @ np.linalg.inv(a) @ np.linalg.inv(g_old)
    return (np.asarray(t_obj_origin, np.float64) @ turn).astype(np.asarray(t_obj_origin).dtype)


GRASP, PLACE = 1, 4  # world/expert.h's keypose order


def canonical_episode_arrays(action: np.ndarray, gripper: np.ndarray, t_obj_origin: np.ndarray,
                             order: int, start_row: int = 0):
    """(action, gripper, t_obj_origin) with canonical yaws; the soft loss's target
    follows the labels (consistent_motion). start_row: the gripper history's
    first row (the robot's initial state) is canonicalised too, it is top-down
    at the ready pose and its bearing is 0, so it stays as it is."""
    new_action = canonical_rows(action, order)
    new_gripper = canonical_rows(gripper, order)
    t = t_obj_origin
    if action.shape[0] > PLACE:
        t = consistent_motion(t_obj_origin, action[GRASP], new_action[GRASP], action[PLACE],
                              new_action[PLACE])
    return new_action, new_gripper, t


def rotation_errors(pred_q: np.ndarray, target_q: np.ndarray):
    """(angle, angle modulo the fingers' half turn) between xyzw quaternions, radians."""
    rp, rt = quat_to_matrix(pred_q), quat_to_matrix(target_q)

    def angle(a, b):
        c = (np.einsum("nij,nij->n", a, b) - 1.0) / 2.0
        return np.arccos(np.clip(c, -1.0, 1.0))

    full = angle(rp, rt)
    half = np.minimum(full, angle(rp, rt @ np.diag([-1.0, -1.0, 1.0])))
    return full, half


def order_name(order: int) -> str:
    return "continuous" if order == CONTINUOUS else str(order)


def label_statistics(root: str) -> dict:
    """How far the expert's hand yaws are from the canonical ones, per object
    symmetry: the fraction of keyposes a half turn, a quarter turn or another
    turn away, and of episodes whose grasp and place turn differently (the
    diagnosis in docs/training.md; `i2a-train labels`)."""
    ep_root = os.path.join(root, "episodes")
    if not os.path.isdir(ep_root):
        raise FileNotFoundError(f"{root}: no 'episodes' folder (expected the output of i2a-world demos)")
    stats: dict = {}
    for name in sorted(os.listdir(ep_root)):
        d = os.path.join(ep_root, name)
        if not os.path.isdir(d):
            continue
        order = read_symmetry_order(d)
        action = np.load(os.path.join(d, "action.npy")).astype(np.float64)
        turns = [abs(canonical_turn(quat_to_matrix(r[3:7]), r[:3], order)) for r in action]
        s = stats.setdefault(order_name(order), {"episodes": 0, "keyposes": 0, "half_turn": 0,
                                                 "quarter_turn": 0, "other": [], "grasp_place_differ": 0})
        s["episodes"] += 1
        s["keyposes"] += len(turns)
        for t in turns:
            if abs(t - math.pi) < 1e-3:
                s["half_turn"] += 1
            elif abs(t - math.pi / 2) < 1e-3:
                s["quarter_turn"] += 1
            elif t > 1e-3:
                s["other"].append(t)
        if len(turns) > PLACE and abs(turns[GRASP] - turns[PLACE]) > 1e-3:
            s["grasp_place_differ"] += 1
    out = {}
    for k, s in stats.items():
        n = max(s["keyposes"], 1)
        out[k] = {"episodes": s["episodes"], "keyposes": s["keyposes"],
                  "keyposes_half_turn_off": s["half_turn"] / n,
                  "keyposes_quarter_turn_off": s["quarter_turn"] / n,
                  "keyposes_other_turn_off": len(s["other"]) / n,
                  "other_turn_median_deg": math.degrees(float(np.median(s["other"]))) if s["other"] else 0.0,
                  "episodes_grasp_and_place_turned_differently": s["grasp_place_differ"] / max(s["episodes"], 1)}
    return out

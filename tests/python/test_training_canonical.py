"""Canonical hand-yaw labels (training/i2a_training/canonical.py).

- a top-down hand turned about its own z axis keeps its position and z
  axis, and lands on the equivalent yaw closest to the bearing from the
  robot base: a half turn for boxes (2), a quarter turn for square boxes
  (4), the bearing itself for cylinders and cups;
- labels already canonical are unchanged (bit for bit in float32 up to the
  quaternion round trip, 1e-6), a label a half turn off is turned by pi;
- a hand that does not point down is left alone (no symmetry claimed);
- the soft loss's target follows the labels: grasp and place turned by
  different amounts compose T_obj with that turn of the object about the
  grasp axis, so an exact object-consistent pair stays exactly consistent;
- the order comes from episode.json's action object, and a folder without
  it is an error naming the file;
- rotation_errors: an exact half turn about the hand's z is pi in full and
  zero modulo the half turn.
"""

import json
import math
import os
import sys
import tempfile
import unittest

import numpy as np

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_training import canonical as c  # noqa: E402
from i2a_training.data import DataError, load_episode  # noqa: E402
from i2a_training.synthetic import write_synthetic_demos  # noqa: E402


def top_down(yaw):
    """world/expert.cpp's top_down(yaw): x = (cos, sin, 0), z down."""
    r = np.zeros((3, 3))
    r[:, 0] = [math.cos(yaw), math.sin(yaw), 0.0]
    r[:, 1] = [math.sin(yaw), -math.cos(yaw), 0.0]
    r[:, 2] = [0.0, 0.0, -1.0]
    return r


def row(x, y, z, yaw, openness=1.0):
    return np.concatenate([[x, y, z], c.matrix_to_quat(top_down(yaw)), [openness]]).astype(np.float32)


def yaw_of_row(r):
    return c.hand_yaw(c.quat_to_matrix(r[3:7].astype(np.float64)))


class CanonicalYaw(unittest.TestCase):
    def test_quaternion_round_trip(self):
        for yaw in np.linspace(-3.1, 3.1, 13):
            r = top_down(yaw)
            np.testing.assert_allclose(c.quat_to_matrix(c.matrix_to_quat(r)), r, atol=1e-12)
            self.assertGreaterEqual(c.matrix_to_quat(r)[3], 0.0)

    def test_half_turn_lands_within_a_quarter_turn_of_the_bearing(self):
        # Bearing of (0.2, 0.2) from the base at x = -0.30: atan2(0.2, 0.5).
        b = math.atan2(0.2, 0.5)
        for yaw in np.linspace(-3.0, 3.0, 25):
            r = row(0.2, 0.2, 0.9, yaw)
            out = c.canonical_rows(r[None], 2)[0]
            np.testing.assert_array_equal(out[:3], r[:3])
            self.assertEqual(out[7], r[7])
            d = c.wrap(yaw_of_row(out) - b)
            self.assertLessEqual(abs(d), math.pi / 2 + 1e-6)
            # the same hand up to the fingers' half turn
            k = c.wrap(yaw_of_row(out) - yaw, math.pi)
            self.assertAlmostEqual(k, 0.0, places=5)
            np.testing.assert_allclose(c.quat_to_matrix(out[3:7].astype(np.float64))[:, 2], [0, 0, -1], atol=1e-6)

    def test_label_already_canonical_is_unchanged_and_a_flipped_one_turns_by_pi(self):
        b = math.atan2(-0.1, 0.6)
        good = row(0.3, -0.1, 0.85, b + 0.4)
        np.testing.assert_allclose(c.canonical_rows(good[None], 2)[0], good, atol=1e-6)
        bad = row(0.3, -0.1, 0.85, b + 0.4 + math.pi)
        out = c.canonical_rows(bad[None], 2)[0]
        self.assertAlmostEqual(c.wrap(yaw_of_row(out) - (b + 0.4)), 0.0, places=5)

    def test_square_box_quarter_turn_and_cylinder_bearing(self):
        b = math.atan2(0.25, 0.3)
        for yaw in np.linspace(-3.0, 3.0, 17):
            sq = c.canonical_rows(row(0.0, 0.25, 0.9, yaw)[None], 4)[0]
            self.assertLessEqual(abs(c.wrap(yaw_of_row(sq) - b)), math.pi / 4 + 1e-6)
            self.assertAlmostEqual(c.wrap(yaw_of_row(sq) - yaw, math.pi / 2), 0.0, places=5)
            cyl = c.canonical_rows(row(0.0, 0.25, 0.9, yaw)[None], c.CONTINUOUS)[0]
            self.assertAlmostEqual(c.wrap(yaw_of_row(cyl) - b), 0.0, places=5)

    def test_a_hand_not_pointing_down_is_left_alone(self):
        r = np.array([[0.1, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0]], np.float32)  # identity: z up
        np.testing.assert_array_equal(c.canonical_rows(r, 2), r)

    def test_soft_target_follows_the_labels(self):
        # A box at (0.2, 0.1): grasp above it at yaw g, T_obj turns it by 0.5 rad
        # about its axis and moves it; place = T * grasp. Labels canonicalised
        # separately may turn the grasp and not the place.
        g = math.atan2(0.1, 0.5) + 2.0   # more than pi/2 off the bearing: turned
        grasp = np.eye(4)
        grasp[:3, :3], grasp[:3, 3] = top_down(g), [0.2, 0.1, 0.8]
        t = np.eye(4)
        t[:3, :3] = c.rot_z(0.5)
        t[:3, 3] = [0.05, -0.3, 0.0]
        t[:3, 3] += np.array([0.2, 0.1, 0.0]) - c.rot_z(0.5) @ np.array([0.2, 0.1, 0.0])  # about the axis
        t[:3, 3] += [0.0, 0.0, 0.0]
        place = t @ grasp
        rows = np.stack([np.concatenate([m[:3, 3], c.matrix_to_quat(m[:3, :3]), [1.0]])
                         for m in (grasp, grasp, grasp, place, place, place)]).astype(np.float32)
        new_rows = c.canonical_rows(rows, 2)
        turned = [abs(c.wrap(yaw_of_row(a) - yaw_of_row(b))) > 1.0 for a, b in zip(rows, new_rows)]
        self.assertTrue(turned[1])
        t_new = c.consistent_motion(t, rows[1], new_rows[1], rows[4], new_rows[4])
        g_new, p_new = c._pose(new_rows[1]), c._pose(new_rows[4])
        np.testing.assert_allclose(t_new @ g_new, p_new, atol=1e-5)
        if turned[1] != turned[4]:
            self.assertGreater(np.abs(t_new - t).max(), 0.1)
        # Nothing turned: the target is T itself.
        np.testing.assert_allclose(c.consistent_motion(t, rows[1], rows[1], rows[4], rows[4]), t, atol=1e-6)

    def test_symmetry_order_from_episode_json(self):
        def ep(shape, dims):
            return {"objects": [{"shape": "cup", "role": "anchor", "dims": [0.04, 0.03, 0.07, 0.008]},
                                {"shape": shape, "role": "action", "dims": dims}]}
        self.assertEqual(c.symmetry_order(ep("box", [0.02, 0.03, 0.05, 0])), 2)
        self.assertEqual(c.symmetry_order(ep("box", [0.025, 0.025, 0.05, 0])), 4)
        self.assertEqual(c.symmetry_order(ep("cylinder", [0.02, 0, 0.07, 0])), c.CONTINUOUS)
        self.assertEqual(c.symmetry_order(ep("cup", [0.03, 0.02, 0.07, 0.008])), c.CONTINUOUS)
        with self.assertRaisesRegex(ValueError, "shape 'cone'"):
            c.symmetry_order(ep("cone", [0.02, 0, 0.07, 0]))
        with self.assertRaisesRegex(ValueError, "role 'action'"):
            c.symmetry_order({"objects": []})

    def test_load_episode_without_episode_json_names_the_file(self):
        with tempfile.TemporaryDirectory() as d:
            write_synthetic_demos(d, episodes=1, size=16)
            e_dir = os.path.join(d, "episodes", "000000")
            load_episode(e_dir)  # plain labels need no episode.json
            with self.assertRaisesRegex(DataError, "episode.json: missing"):
                load_episode(e_dir, canonical_yaw=True)
            with open(os.path.join(e_dir, "episode.json"), "w") as f:
                json.dump({"objects": [{"shape": "box", "role": "action", "dims": [0.02, 0.03, 0.05, 0]}]}, f)
            e = load_episode(e_dir, canonical_yaw=True)
            plain = load_episode(e_dir)
            np.testing.assert_array_equal(e.action[:, :3], plain.action[:, :3])
            np.testing.assert_array_equal(e.rgb, plain.rgb)

    def test_rotation_errors_modulo_the_half_turn(self):
        q = c.matrix_to_quat(top_down(0.3))[None]
        flipped = c.matrix_to_quat(top_down(0.3 + math.pi))[None]
        off = c.matrix_to_quat(top_down(0.3 + math.pi + 0.1))[None]
        full, half = c.rotation_errors(q, flipped)
        self.assertAlmostEqual(float(full[0]), math.pi, places=5)
        self.assertAlmostEqual(float(half[0]), 0.0, places=5)
        full, half = c.rotation_errors(q, off)
        self.assertAlmostEqual(float(half[0]), 0.1, places=5)


if __name__ == "__main__":
    unittest.main()


class HistoryNoise(unittest.TestCase):
    """ChunkSampler's history noise: only the positions of reached states
    (keyframe >= 1) move, by the seeded draw; targets, images, the initial
    state and the quaternions stay; the same seed gives the same batch."""

    def test_noise_on_reached_states_only(self):
        from i2a_training.data import ChunkSampler, load_demonstrations
        with tempfile.TemporaryDirectory() as d:
            write_synthetic_demos(d, episodes=3, size=16)
            demos = load_demonstrations(d)
            plain = ChunkSampler(demos, 3, 4, seed=5, scale_range=None).batch()
            noisy = ChunkSampler(demos, 3, 4, seed=5, scale_range=None, history_noise=0.01).batch()
            again = ChunkSampler(demos, 3, 4, seed=5, scale_range=None, history_noise=0.01).batch()
            for k in plain:
                if k != "history":
                    self.assertTrue(bool((plain[k] == noisy[k]).all()), k)
            np.testing.assert_array_equal(noisy["history"].numpy(), again["history"].numpy())
            diff = (noisy["history"] - plain["history"]).numpy()
            np.testing.assert_array_equal(diff[..., 3:], 0.0)
            # A history row equal to the episode's initial state (keyframe 0) is exact.
            starts = np.stack([e.gripper[0] for e in demos.episodes])
            is_start = np.array([[any(np.array_equal(r, s) for s in starts) for r in h]
                                 for h in plain["history"].numpy()])
            self.assertTrue(is_start.any() and (~is_start).any())
            self.assertTrue(np.all(diff[is_start] == 0.0))
            moved = np.abs(diff[~is_start][:, :3])
            self.assertTrue(np.all(moved > 0.0))
            self.assertLess(float(moved.std()), 0.02)
            self.assertGreater(float(moved.std()), 0.002)
            with self.assertRaisesRegex(ValueError, "history noise"):
                ChunkSampler(demos, 3, 4, seed=5, history_noise=float("nan"))


class LabelStatistics(unittest.TestCase):
    def test_counts_half_turns_per_symmetry(self):
        with tempfile.TemporaryDirectory() as d:
            b = math.atan2(0.0, 0.5)  # bearing of (0.2, 0) from the base: 0
            for i, (shape, dims, yaws) in enumerate([
                    ("box", [0.02, 0.03, 0.05, 0], [0.1, 0.1, 0.1, 0.1 + math.pi, 0.1 + math.pi, 0.1 + math.pi]),
                    ("cylinder", [0.02, 0, 0.07, 0], [0.5] * 6)]):
                e = os.path.join(d, "episodes", f"{i:06d}")
                os.makedirs(e)
                np.save(os.path.join(e, "action.npy"), np.stack([row(0.2, 0.0, 0.9, b + y) for y in yaws]))
                with open(os.path.join(e, "episode.json"), "w") as f:
                    json.dump({"objects": [{"shape": shape, "role": "action", "dims": dims}]}, f)
            s = c.label_statistics(d)
            self.assertEqual(s["2"]["episodes"], 1)
            self.assertAlmostEqual(s["2"]["keyposes_half_turn_off"], 0.5)
            self.assertEqual(s["2"]["episodes_grasp_and_place_turned_differently"], 1.0)
            self.assertAlmostEqual(s["continuous"]["keyposes_other_turn_off"], 1.0)
            self.assertAlmostEqual(s["continuous"]["other_turn_median_deg"], math.degrees(0.5), places=3)
            self.assertEqual(s["continuous"]["episodes_grasp_and_place_turned_differently"], 0.0)

"""The project's PyTorch reference against the official golden data.

Loads ../shared/fixtures/official/small/checkpoint.pth, infers the config
(bounds from gripper_loc_bounds.npy, which already holds the buffer),
replays the recorded noise and compares every intermediate the manifest
lists: max |err| / max |ref| per tensor, printed as a table. Chained through
the whole model the bound is 1e-5 relative (x0 estimates: 1e-4, see below);
parts that do not depend on the BLAS library are checked bit for bit in
isolation: schedules, input and output conversion, FPS indices, and the
sampler step fed the reference's own inputs ("teacher forcing"), and the
head is checked per step the same way.
"""

import json
import os
import unittest

import numpy as np
import torch

import i2a_test_support as sup
from i2a_reference.config import infer_config
from i2a_reference.encoder import Fixed
from i2a_reference.fps import farthest_point_sampling
from i2a_reference.head import denoising_head
from i2a_reference.model import _Noise, _output_conversion, run_policy
from i2a_reference.sampler import ddpm_step
from i2a_reference.schedules import inference_timesteps, schedules
from i2a_reference.weights import Weights, strip_module_prefix

INPUTS = ("rgb_obs", "pcd_obs", "instruction", "curr_gripper", "gt_matrix", "trajectory_mask")
NOISE = ("noise_init", "noise_pos_steps", "noise_rot_steps")
NOT_COMPARED = set(INPUTS) | {"gripper_loc_bounds", "checkpoint"}
CHAINED_TOL = 1e-5
# x0 = (x - sqrt(1 - abar) eps) / sqrt(abar): at t = 99 the rotation
# schedule has sqrt(abar) ~ 1e-2, which multiplies a 1e-7 eps difference into
# ~1e-5 of the clip range; isolated, the step is checked bit for bit.
X0_TOL = 1e-4


class ReferenceVsOfficial(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = sup.require_official_small()
        torch.set_num_threads(1)
        ck = torch.load(os.path.join(cls.dir, "checkpoint.pth"), map_location="cpu")
        cls.sd = strip_module_prefix(ck["weight"])
        with open(os.path.join(cls.dir, "manifest.json")) as f:
            cls.manifest = json.load(f)
        bounds = cls.load("gripper_loc_bounds")
        cls.cfg = infer_config(cls.sd, workspace_bounds=bounds,
                               num_heads=cls.manifest["config"]["num_attn_heads"])
        cls.inputs = {k: cls.load(k) for k in INPUTS}
        noise = {k: cls.load(k) for k in NOISE}
        cls.out, cls.rec = run_policy(cls.sd, cls.cfg, cls.inputs, noise=noise, record=True)

    @classmethod
    def load(cls, name):
        return np.load(os.path.join(cls.dir, name + ".npy"))

    def test_config_matches_manifest(self):
        c = self.manifest["config"]
        self.assertEqual(self.cfg.architecture, "imagine2act")
        self.assertEqual(self.cfg.embedding_dim, c["embedding_dim"])
        self.assertEqual(self.cfg.nhist, c["nhist"])
        self.assertEqual(self.cfg.backbone_width, c["width"])
        self.assertEqual(self.cfg.backbone_layers, (3, 4, 6, 3))
        self.assertEqual(self.cfg.vl_attention_layers, c["num_vis_ins_attn_layers"])
        self.assertEqual((self.cfg.gripper_context_layers, self.cfg.cross_attn_layers,
                          self.cfg.self_attn_layers, self.cfg.rotation_self_attn_layers,
                          self.cfg.position_self_attn_layers, self.cfg.lang_attention_layers),
                         (3, 2, 4, 2, 2, 1))
        self.assertEqual(self.cfg.instruction_dim, 512)
        self.assertEqual(self.cfg.num_fps_tokens, 409)

    def test_every_intermediate(self):
        rows, failures = [], []
        names = sorted(n[:-4] for n in self.manifest["files"] if n.endswith(".npy"))
        for name in names:
            if name in NOT_COMPARED:
                continue
            self.assertIn(name, self.rec, f"reference did not produce '{name}'")
            row = sup.compare_row(name, self.rec[name], self.load(name))
            rows.append(row)
            ref = self.load(name)
            if ref.dtype.kind in "iub":
                if not row[4]:
                    failures.append(f"{name}: integer tensor differs")
                continue
            tol = X0_TOL if name.startswith("steps_x0_") else CHAINED_TOL
            if row[3] > tol:
                failures.append(f"{name}: rel {row[3]:.3e} > {tol:g}")
        print("\n" + sup.report("reference vs official small (chained, recorded noise):", rows))
        exact = sum(1 for r in rows if r[4])
        print(f"  {exact} of {len(rows)} tensors bit-exact")
        self.assertEqual(failures, [])
        self.assertGreater(len(rows), 35)

    def test_schedules_bit_exact(self):
        s = schedules(self.cfg)
        for mine, theirs in (("diffusion.position.betas", "sched_pos_betas"),
                             ("diffusion.position.alphas_cumprod", "sched_pos_alphas_cumprod"),
                             ("diffusion.rotation.betas", "sched_rot_betas"),
                             ("diffusion.rotation.alphas_cumprod", "sched_rot_alphas_cumprod")):
            np.testing.assert_array_equal(s[mine].numpy(), self.load(theirs), err_msg=mine)
        np.testing.assert_array_equal(inference_timesteps(100, 100), self.load("sched_timesteps"))

    def test_input_conversion_bit_exact(self):
        np.testing.assert_array_equal(self.rec["curr_gripper_internal"],
                                      self.load("curr_gripper_internal"))
        np.testing.assert_array_equal(self.rec["context"], self.load("context"))
        np.testing.assert_array_equal(self.rec["rgb_normalized"], self.load("rgb_normalized"))

    def test_fps_isolated_identical(self):
        feats = self.load("context_feats").astype(np.float64)
        got = farthest_point_sampling(feats, self.cfg.num_fps_tokens)
        np.testing.assert_array_equal(got, self.load("fps_indices"))
        np.testing.assert_array_equal(self.rec["fps_indices"], self.load("fps_indices"))

    def test_sampler_teacher_forced_bit_exact(self):
        sched = schedules(self.cfg)
        ts = self.load("steps_timestep")[:, 0]
        traj, eps = self.load("steps_trajectory_in"), self.load("steps_eps")
        zp, zr = self.load("noise_pos_steps"), self.load("noise_rot_steps")
        for k, t in enumerate(ts.tolist()):
            prev_t = int(ts[k + 1]) if k + 1 < len(ts) else -1
            x, e = torch.from_numpy(traj[k]), torch.from_numpy(eps[k])
            pos, x0p = ddpm_step(e[..., :3], t, prev_t, x[..., :3],
                                 sched["diffusion.position.alphas_cumprod"],
                                 torch.from_numpy(zp[k]) if t > 0 else None)
            rot, x0r = ddpm_step(e[..., 3:9], t, prev_t, x[..., 3:9],
                                 sched["diffusion.rotation.alphas_cumprod"],
                                 torch.from_numpy(zr[k]) if t > 0 else None)
            for got, name in ((x0p, "steps_x0_pos"), (x0r, "steps_x0_rot"),
                              (pos, "steps_prev_pos"), (rot, "steps_prev_rot")):
                np.testing.assert_array_equal(got.numpy(), self.load(name)[k],
                                              err_msg=f"{name} at t={t}")

    def test_output_conversion_bit_exact(self):
        final = torch.from_numpy(self.load("trajectory_final_internal"))
        bounds = torch.tensor(self.load("gripper_loc_bounds"))
        got = _output_conversion(final.clone(), self.cfg, bounds)
        np.testing.assert_array_equal(got.numpy(), self.load("output_trajectory"))

    def test_head_teacher_forced_every_step(self):
        fixed = Fixed(*(torch.from_numpy(self.load(n)) for n in
                        ("context_feats", "context", "instr_feats", "adaln_gripper_feats",
                         "fps_feats", "fps_pos")))
        w = Weights(self.sd)
        traj, eps, ts = self.load("steps_trajectory_in"), self.load("steps_eps"), self.load("steps_timestep")
        worst, worst_t = 0.0, None
        with torch.no_grad():
            for k in range(traj.shape[0]):
                out = denoising_head(w, self.cfg, torch.from_numpy(traj[k]),
                                     torch.from_numpy(ts[k]), fixed).numpy()
                rel = sup.rel_error(out, eps[k])
                if rel >= worst:
                    worst, worst_t = rel, int(ts[k][0])
        print(f"\nhead teacher-forced on 100 steps: worst steps_eps rel {worst:.3e} (t={worst_t})")
        self.assertLessEqual(worst, CHAINED_TOL)

    def test_seeded_noise_is_the_official_stream(self):
        # manifest: torch.manual_seed(2) right before inference; a seed names the draws.
        seed = self.manifest["seeds"]["torch.manual_seed before inference"]
        rng = _Noise(None, seed, 1, 2, 100)
        np.testing.assert_array_equal(rng.draw("noise_init", 0, (1, 2, 9)).numpy(),
                                      self.load("noise_init"))
        zp, zr = self.load("noise_pos_steps"), self.load("noise_rot_steps")
        for k in range(99):
            np.testing.assert_array_equal(rng.draw("noise_pos_steps", k, (1, 2, 3)).numpy(), zp[k])
            np.testing.assert_array_equal(rng.draw("noise_rot_steps", k, (1, 2, 6)).numpy(), zr[k])


if __name__ == "__main__":
    unittest.main()

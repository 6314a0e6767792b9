#!/usr/bin/python3
"""rqf-export on a real checkpoint (a smoke run of rqf-train), checked by a second runtime: Python's onnx
(its checker) and PyTorch (the initialisers read into an equivalent nn.Sequential) give the C++ policy's
coefficients on 1,000 real observations per agent within 1e-5, and the exact order-2 argmax of those
coefficients is the C++ policy's greedy action. The .npz arrays load with numpy and give the same network.
Usage errors exit 2.

Environment (set by CTest): RQF_TRAIN, RQF_EXPORT, RQF_SOURCE_DIR."""

import csv
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

try:
    import onnx
    import onnx.numpy_helper
    import torch
    MISSING = None
except ImportError as e:  # the machine lacks python3-onnx or python3-torch (deploy/setup.sh installs both)
    MISSING = str(e)

TRAIN = os.environ.get("RQF_TRAIN", "")
EXPORT = os.environ.get("RQF_EXPORT", "")
SMOKE = os.path.join(os.environ.get("RQF_SOURCE_DIR", "."), "configs", "smoke.textproto")
PROBE_STEPS = 1000


def run(*argv, timeout=300):
    return subprocess.run(list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)


def sequential_from_onnx(model):
    """The coefficient network as PyTorch layers, from the ONNX graph's nodes and initialisers (float64)."""
    weights = {t.name: torch.from_numpy(onnx.numpy_helper.to_array(t).astype(np.float64))
               for t in model.graph.initializer}
    layers = []
    for node in model.graph.node:
        if node.op_type == "Gemm":
            transposed = {a.name: a.i for a in node.attribute}.get("transB", 0) == 1
            w, b = weights[node.input[1]], weights[node.input[2]]
            linear = torch.nn.Linear(w.shape[1] if transposed else w.shape[0], b.shape[0], dtype=torch.float64)
            with torch.no_grad():
                linear.weight.copy_(w if transposed else w.T)
                linear.bias.copy_(b)
            layers.append(linear)
        elif node.op_type == "Tanh":
            layers.append(torch.nn.Tanh())
        elif node.op_type == "Relu":
            layers.append(torch.nn.ReLU())
        else:
            raise AssertionError(f"unexpected node {node.op_type}")
    return torch.nn.Sequential(*layers)


def exact_argmax(c, exponents, scale):
    """max over [-1, 1]^2 of sum_k c_k scale_k a1^e1 a2^e2 for an order-2 polynomial basis: the best of the
    interior stationary point, each edge's stationary point and the four corners."""
    coef = {tuple(e): ck * sk for e, ck, sk in zip(exponents, c, scale)}
    g = lambda e: coef.get(e, 0.0)
    # Q = q0 + b1 a1 + b2 a2 + A11 a1^2 + A12 a1 a2 + A22 a2^2
    q0, b1, b2, a11, a12, a22 = g((0, 0)), g((1, 0)), g((0, 1)), g((2, 0)), g((1, 1)), g((0, 2))
    value = lambda a1, a2: q0 + b1 * a1 + b2 * a2 + a11 * a1 * a1 + a12 * a1 * a2 + a22 * a2 * a2
    candidates = [(x, y) for x in (-1.0, 1.0) for y in (-1.0, 1.0)]
    det = 4 * a11 * a22 - a12 * a12
    if abs(det) > 1e-12:
        x = (-2 * a22 * b1 + a12 * b2) / det
        y = (-2 * a11 * b2 + a12 * b1) / det
        candidates.append((x, y))
    for fixed in (-1.0, 1.0):
        if abs(a11) > 1e-12:  # a2 fixed: dQ/da1 = b1 + 2 a11 a1 + a12 a2 = 0
            candidates.append((-(b1 + a12 * fixed) / (2 * a11), fixed))
        if abs(a22) > 1e-12:
            candidates.append((fixed, -(b2 + a12 * fixed) / (2 * a22)))
    inside = [(x, y) for x, y in candidates if -1 <= x <= 1 and -1 <= y <= 1]
    best = max(inside, key=lambda a: value(*a))
    return best, value(*best)


@unittest.skipIf(MISSING is not None, f"no second runtime: {MISSING}")
class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rqf-export-test-")
        cls.run_dir = os.path.join(cls.tmp, "run")
        trained = run(TRAIN, "--config", SMOKE, "--run-dir", cls.run_dir, "--no-progress", "--log-level", "warn")
        if trained.returncode != 0:
            raise RuntimeError(f"rqf-train failed ({trained.returncode}):\n{trained.stderr[-3000:]}")
        cls.onnx_out = os.path.join(cls.tmp, "policy.onnx")
        cls.probe = os.path.join(cls.tmp, "probe.csv")
        cls.exported = run(EXPORT, "--run-dir", cls.run_dir, "--all", "--out", cls.onnx_out, "--probe-out",
                           cls.probe, "--probe-steps", str(PROBE_STEPS))
        with open(cls.probe, newline="") as f:
            cls.rows = list(csv.DictReader(f))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def agent_rows(self, agent):
        rows = [r for r in self.rows if r["agent"] == str(agent)]
        obs = np.array([[float(r[f"obs_{i}"]) for i in range(42)] for r in rows])
        coef = np.array([[float(r[f"coef_{k}"]) for k in range(6)] for r in rows])
        greedy = np.array([[float(r["greedy_0"]), float(r["greedy_1"])] for r in rows])
        return obs, coef, greedy

    def test_every_agent_is_written_and_passes_pythons_onnx_checker(self):
        self.assertEqual(self.exported.returncode, 0, self.exported.stderr)
        for agent in range(4):
            path = os.path.join(self.tmp, f"policy.agent{agent}.onnx")
            model = onnx.load(path)
            onnx.checker.check_model(model)
            meta = {p.key: p.value for p in model.metadata_props}
            self.assertEqual(meta["rqf.agent"], str(agent))
            self.assertEqual(meta["rqf.format"], "rqf-policy-coefficients/1")
            self.assertEqual(meta["rqf.basis.exponents"], "0 0;0 1;0 2;1 0;1 1;2 0")
            with open(os.path.join(self.run_dir, "config.textproto")) as f:
                self.assertIn(meta["rqf.config_hash"], f.read())

    def test_pytorch_gives_the_cpp_coefficients_on_1000_real_observations(self):
        for agent in range(4):
            network = sequential_from_onnx(onnx.load(os.path.join(self.tmp, f"policy.agent{agent}.onnx")))
            obs, coef, _ = self.agent_rows(agent)
            self.assertEqual(len(obs), PROBE_STEPS)
            with torch.no_grad():
                ours = network(torch.from_numpy(obs)).numpy()
            error = np.abs(ours - coef) / np.maximum(1.0, np.abs(coef))
            self.assertLess(error.max(), 1e-5, f"agent {agent}")

    def test_the_exact_argmax_of_the_onnx_coefficients_is_the_cpp_greedy_action(self):
        model = onnx.load(os.path.join(self.tmp, "policy.agent1.onnx"))
        meta = {p.key: p.value for p in model.metadata_props}
        exponents = [tuple(int(v) for v in term.split()) for term in meta["rqf.basis.exponents"].split(";")]
        scale = [float(v) for v in meta["rqf.basis.term_scale"].split()]
        network = sequential_from_onnx(model)
        obs, _, greedy = self.agent_rows(1)
        with torch.no_grad():
            coefficients = network(torch.from_numpy(obs)).numpy()
        for c, cpp in zip(coefficients, greedy):
            action, _ = exact_argmax(c, exponents, scale)
            np.testing.assert_allclose(action, cpp, atol=1e-3)

    def test_the_npz_arrays_give_the_same_network(self):
        npz_path = os.path.join(self.tmp, "policy.npz")
        result = run(EXPORT, "--run-dir", self.run_dir, "--format", "npz", "--out", npz_path)
        self.assertEqual(result.returncode, 0, result.stderr)
        arrays = np.load(npz_path)
        self.assertEqual(arrays["basis_exponents"].tolist(), [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [2, 0]])
        model = onnx.load(os.path.join(self.tmp, "policy.agent3.onnx"))
        for t in model.graph.initializer:
            np.testing.assert_array_equal(arrays[f"agent3.{t.name}"], onnx.numpy_helper.to_array(t))

    def test_an_out_ending_in_npz_is_an_npz_archive_without_format(self):
        npz_path = os.path.join(self.tmp, "by-name.npz")
        result = run(EXPORT, "--run-dir", self.run_dir, "--out", npz_path)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(np.load(npz_path)["basis_exponents"].shape, (6, 2))
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "by-name.agent0.npz")))

    def test_a_format_that_contradicts_the_out_name_exits_2_and_writes_nothing(self):
        out = os.path.join(self.tmp, "contradiction.npz")
        result = run(EXPORT, "--run-dir", self.run_dir, "--format", "onnx", "--out", out)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn(f"--format onnx contradicts --out {out}", result.stderr)
        self.assertEqual([n for n in os.listdir(self.tmp) if n.startswith("contradiction")], [])

    def test_usage_errors_exit_2(self):
        for argv in ([], ["--run-dir", self.run_dir], ["--run-dir", self.tmp, "--out", "x.onnx"],
                     ["--checkpoint", os.path.join(self.tmp, "none.binpb"), "--out", "x.onnx"],
                     ["--run-dir", self.run_dir, "--agent", "9", "--out", "x.onnx"],
                     ["--run-dir", self.run_dir, "--format", "tflite", "--out", "x"]):
            result = run(EXPORT, *argv)
            self.assertEqual(result.returncode, 2, f"{argv}: {result.stderr}")
        self.assertEqual(run(EXPORT, "--help").returncode, 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)

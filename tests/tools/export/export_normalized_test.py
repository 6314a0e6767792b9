#!/usr/bin/python3
"""An exported policy of a run with network.observation_normalization acts from raw observations: a smoke run
of rqf-train with the normalisation on, its newest checkpoint exported to ONNX, and the exported network on the
probe's 1,000 raw observations per agent gives, within 1e-5, what a re-derivation in NumPy gives: the trained
network (the checkpoint's normalized_prediction, decoded by protoc from idl/checkpoint.proto) applied to
(x - mean) / sqrt(m2 / count + 0.01) with the checkpoint's statistics. The checkpoint's frame (24 bytes: magic,
length, CRC-32 of the payload, CRC-32 of the header) is checked with zlib before decoding.

Environment (set by CTest): RQF_TRAIN, RQF_EXPORT, RQF_SOURCE_DIR."""

import csv
import glob
import os
import re
import shutil
import struct
import subprocess
import tempfile
import unittest
import zlib

import numpy as np

try:
    import onnx
    import onnx.numpy_helper
    MISSING = None
except ImportError as e:  # the machine lacks python3-onnx (deploy/setup.sh installs it)
    MISSING = str(e)

TRAIN = os.environ.get("RQF_TRAIN", "")
EXPORT = os.environ.get("RQF_EXPORT", "")
SOURCE = os.environ.get("RQF_SOURCE_DIR", ".")
SMOKE = os.path.join(SOURCE, "configs", "smoke.textproto")
PROBE_STEPS = 1000
VARIANCE_FLOOR = 0.01  # ObservationNormalizer::kVarianceFloor


def run(*argv, stdin=None, timeout=300):
    return subprocess.run(list(argv), input=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          timeout=timeout)


def checkpoint_payload(path):
    """The serialised Checkpoint inside the file's frame (learner/checksummed_file.h), its CRCs checked."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x00RQFCRC\n", "not a framed checkpoint"
    length, payload_crc, header_crc = struct.unpack("<QII", data[8:24])
    assert zlib.crc32(data[:20]) == header_crc, "header CRC"
    payload = data[24:]
    assert len(payload) == length, "length"
    assert zlib.crc32(payload) == payload_crc, "payload CRC"
    return payload


def agent_blocks(text):
    """The text format's top-level `agents { ... }` blocks, in order."""
    blocks, depth, start = [], 0, None
    for m in re.finditer(r"^(\s*)(agents \{|.*\{|\})\s*$", text, re.M):
        line = m.group(2)
        if line == "agents {" and depth == 0:
            start = m.end()
        if line.endswith("{"):
            depth += 1
        else:
            depth -= 1
            if depth == 0 and start is not None:
                blocks.append(text[start:m.start()])
                start = None
    return blocks


def repeated(block, name):
    return np.array([float(v) for v in re.findall(rf"^\s*{name}: (\S+)$", block, re.M)])


def sub_block(block, name):
    m = re.search(rf"^  {name} \{{\n(.*?)^  \}}", block, re.M | re.S)
    assert m, f"no {name}"
    return m.group(1)


def forward(parameters, sizes, x):
    """The Mlp of common/learning/mlp.h: W_l (out x in, column-major) then b_l per layer; tanh hidden."""
    offset = 0
    for l in range(len(sizes) - 1):
        n_in, n_out = sizes[l], sizes[l + 1]
        w = parameters[offset:offset + n_in * n_out].reshape((n_in, n_out)).T  # column-major
        offset += n_in * n_out
        b = parameters[offset:offset + n_out]
        offset += n_out
        x = x @ w.T + b
        if l < len(sizes) - 2:
            x = np.tanh(x)
    assert offset == len(parameters)
    return x


def onnx_forward(model, x):
    weights = {t.name: onnx.numpy_helper.to_array(t).astype(np.float64) for t in model.graph.initializer}
    for node in model.graph.node:
        if node.op_type == "Gemm":
            transposed = {a.name: a.i for a in node.attribute}.get("transB", 0) == 1
            w = weights[node.input[1]]
            x = x @ (w.T if transposed else w) + weights[node.input[2]]
        elif node.op_type == "Tanh":
            x = np.tanh(x)
        else:
            raise AssertionError(f"unexpected node {node.op_type}")
    return x


@unittest.skipIf(MISSING is not None, f"no second runtime: {MISSING}")
class ExportNormalizedTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rqf-export-normalized-test-")
        run_dir = os.path.join(cls.tmp, "run")
        trained = run(TRAIN, "--config", SMOKE, "--run-dir", run_dir, "--no-progress", "--log-level", "warn",
                      "--set", "network.observation_normalization=true")
        if trained.returncode != 0:
            raise RuntimeError(f"rqf-train failed ({trained.returncode}):\n{trained.stderr[-3000:].decode()}")
        checkpoints = [p for p in glob.glob(os.path.join(run_dir, "checkpoints", "ckpt-*.binpb"))
                       if re.fullmatch(r"ckpt-\d+\.binpb", os.path.basename(p))]  # not the sidecars
        cls.checkpoint = max(checkpoints, key=lambda p: int(re.search(r"ckpt-(\d+)", p).group(1)))
        cls.probe = os.path.join(cls.tmp, "probe.csv")
        cls.exported = run(EXPORT, "--checkpoint", cls.checkpoint, "--all", "--out",
                           os.path.join(cls.tmp, "policy.onnx"), "--probe-out", cls.probe,
                           "--probe-steps", str(PROBE_STEPS))
        decoded = run("protoc", f"-I{os.path.join(SOURCE, 'idl')}", "--decode=rqf.checkpoint.Checkpoint",
                      os.path.join(SOURCE, "idl", "checkpoint.proto"), stdin=checkpoint_payload(cls.checkpoint))
        if decoded.returncode != 0:
            raise RuntimeError(f"protoc --decode failed:\n{decoded.stderr.decode()}")
        cls.agents = agent_blocks(decoded.stdout.decode())
        with open(cls.probe, newline="") as f:
            cls.rows = list(csv.DictReader(f))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_the_exported_policy_on_raw_observations_is_the_trained_network_on_normalised_ones(self):
        self.assertEqual(self.exported.returncode, 0, self.exported.stderr.decode())
        self.assertEqual(len(self.agents), 4)
        for agent, block in enumerate(self.agents):
            sizes = [int(v) for v in re.findall(r"^  layer_sizes: (\d+)$", block, re.M)]
            trained = repeated(block, "  normalized_prediction")
            statistics = sub_block(block, "observation_statistics")
            count = int(re.search(r"count: (\d+)", statistics).group(1))
            mean, m2 = repeated(statistics, "    mean"), repeated(statistics, "    m2")
            self.assertEqual(len(mean), sizes[0])
            self.assertGreater(count, 1000, "the learner saw the run's observations")
            # The statistics are not the identity: the normalisation changes the inputs.
            self.assertGreater(np.abs(mean).max(), 0.05)
            rows = [r for r in self.rows if r["agent"] == str(agent)]
            self.assertEqual(len(rows), PROBE_STEPS)
            raw = np.array([[float(r[f"obs_{i}"]) for i in range(sizes[0])] for r in rows])
            ours = forward(trained, sizes, (raw - mean) / np.sqrt(m2 / count + VARIANCE_FLOOR))
            exported = onnx_forward(onnx.load(os.path.join(self.tmp, f"policy.agent{agent}.onnx")), raw)
            error = np.abs(exported - ours) / np.maximum(1.0, np.abs(ours))
            self.assertLess(error.max(), 1e-5, f"agent {agent}")
            # And the C++ policy (the probe's coefficients) is the same function.
            coef = np.array([[float(r[f"coef_{k}"]) for k in range(sizes[-1])] for r in rows])
            self.assertLess((np.abs(coef - ours) / np.maximum(1.0, np.abs(ours))).max(), 1e-5, f"agent {agent}")


if __name__ == "__main__":
    unittest.main(verbosity=2)

#!/usr/bin/env python3
"""PyTorch reference of one RQF / IQF learner update, timed, for rqf-bench-learner.

The update is the same work as the C++ learner's (see docs/BENCHMARKS.md and issue 2, "Benchmark"):
  4 agents, each a prediction and a target MLP 42 -> 256 -> 256 -> 256 -> 6 (tanh hidden, linear output =
  the 6 coefficients c(s) of the order-2 polynomial basis over a = (a1, a2)),
  phi(a) = [1, a2, a2^2, a1, a1*a2, a1^2],  Q(s, a) = c(s) . phi(a);
  a batch of B = 512 joint transitions; the target takes, per agent, the max of Q_target(s', .) over M = 1000
  candidate actions drawn uniformly in [-1, 1]^2 (one set per agent shared by the batch, fresh every update);
  RQF:  y = r + gamma (1 - t) sum_j c_j m_j,  loss = mean (y - sum_j c_j Q_j(s_j, a_j))^2
  IQF:  y_j = r + gamma (1 - t) m_j,          loss_j = mean (y_j - Q_j(s_j, a_j))^2
  then one Adam step (lr 1e-4, betas 0.9/0.999, eps 1e-8) and a soft target update (tau = 0.01) per agent.

Which BLAS torch uses is decided by the dynamic loader before this script starts (LD_LIBRARY_PATH, and
OPENBLAS_CORETYPE for OpenBLAS's kernel): run_torch_reference.sh sets it. This script reports what was
actually loaded, checks that the loaded BLAS multiplies correctly (against float64 sums done without any
BLAS) before timing anything, and refuses to time a BLAS that does not.

Modes:
  (default)          time the update, human-readable lines, then ONE JSON object as the last line.
  --dump-trace FILE  run a few updates from the fixed seed and save the losses and final parameters (.npz).
  --verify           compare this process's trace against a float64 trace computed under Debian's
                     reference BLAS in a child process (the whole-update correctness check).
  --sweep            run BLAS / kernel / thread / formulation configurations, each in a child process, and
                     print the table of median ms per update (wall time, and process CPU time, which other
                     jobs on the shared cores disturb less).
Exit status: 0 ok, 2 torch not importable, 3 the loaded BLAS computes wrong results, 4 verify failed.
"""

import argparse
import copy
import ctypes
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from typing import List

try:
    import numpy as np
    import torch
except ImportError as e:  # the wrapper checks too; this is for direct callers
    print(f"torch_reference: cannot import torch/numpy ({e}); install python3-torch python3-numpy "
          f"(deploy/setup.sh) and run with Debian's /usr/bin/python3", file=sys.stderr)
    sys.exit(2)

# Shapes of the paper's update.
NUM_AGENTS = 4
OBS_DIM = 42
HIDDEN = (256, 256, 256)
ACTION_DIM = 2
NUM_COEFFS = 6  # C(2 + 2, 2)
BATCH = 512
NUM_CANDIDATES = 1000
GAMMA = 0.99
TAU = 0.01
LR = 1e-4
# paper_before graph: every agent's team weight c_j = sum_i w_ij = 4.
TEAM_WEIGHTS = (4.0, 4.0, 4.0, 4.0)

LIB_DIR = "/usr/lib/x86_64-linux-gnu"
# name -> directories to put first in LD_LIBRARY_PATH: they hold the libblas.so.3 and liblapack.so.3 (and, for
# OpenBLAS, the libopenblas.so.0 that its liblapack needs) that libtorch_cpu then loads instead of the system's
# alternatives. Both must move together: a liblapack.so.3 from OpenBLAS would otherwise pull OpenBLAS in.
BLAS_DIRS = {
    "reference": (f"{LIB_DIR}/blas", f"{LIB_DIR}/lapack"),
    "openblas-pthread": (f"{LIB_DIR}/openblas-pthread",),
    "openblas-openmp": (f"{LIB_DIR}/openblas-openmp",),
    "openblas-serial": (f"{LIB_DIR}/openblas-serial",),
}


# --------------------------------------------------------------------------------------------------
# The update's pieces.


def polynomial_basis(a):
    """Order-2 polynomial basis of a 2-d action: (..., 2) -> (..., 6), terms [1, a2, a2^2, a1, a1 a2, a1^2]."""
    a1 = a[..., 0]
    a2 = a[..., 1]
    return torch.stack((torch.ones_like(a1), a2, a2 * a2, a1, a1 * a2, a1 * a1), dim=-1)


def make_agent_nets(seed, dtype):
    """4 prediction and 4 target nn.Sequential, target = copy of prediction (torch's default init)."""
    torch.manual_seed(seed)
    sizes = (OBS_DIM,) + HIDDEN + (NUM_COEFFS,)
    pred, targ = [], []
    for _ in range(NUM_AGENTS):
        layers = []
        for i in range(len(sizes) - 1):
            layers.append(torch.nn.Linear(sizes[i], sizes[i + 1]))
            if i < len(sizes) - 2:
                layers.append(torch.nn.Tanh())
        net = torch.nn.Sequential(*layers).to(dtype)
        t = copy.deepcopy(net)
        for p in t.parameters():
            p.requires_grad_(False)
        pred.append(net)
        targ.append(t)
    return pred, targ


def make_batch(seed, dtype):
    """Random joint transitions: per agent obs (4, B, 42), action (4, B, 2) in [-1, 1], next obs; r, t (B)."""
    # Drawn in float32 whatever the dtype, so that a float64 run sees the same numbers.
    g = torch.Generator().manual_seed(seed + 1)
    s = torch.randn(NUM_AGENTS, BATCH, OBS_DIM, generator=g).to(dtype)
    a = (torch.rand(NUM_AGENTS, BATCH, ACTION_DIM, generator=g) * 2 - 1).to(dtype)
    s2 = torch.randn(NUM_AGENTS, BATCH, OBS_DIM, generator=g).to(dtype)
    r = torch.randn(BATCH, generator=g).to(dtype)
    t = (torch.rand(BATCH, generator=g) < 0.05).to(dtype)
    return s, a, s2, r, t


def sample_candidates(gen, dtype):
    """M candidate actions per agent, uniform in [-1, 1]^2, shared by the batch: (4, M, 2), drawn in float32."""
    return (torch.rand(NUM_AGENTS, NUM_CANDIDATES, ACTION_DIM, generator=gen) * 2 - 1).to(dtype)


class LoopLearner:
    """The way most PyTorch code is written: 4 nn.Sequential per role, one Adam each, a Python loop over agents."""

    name = "loop"

    def __init__(self, seed, dtype, foreach):
        self.pred, self.targ = make_agent_nets(seed, dtype)
        self.opts = [torch.optim.Adam(n.parameters(), lr=LR, betas=(0.9, 0.999), eps=1e-8, foreach=foreach)
                     for n in self.pred]
        self.foreach = foreach
        self.pred_params = [list(n.parameters()) for n in self.pred]
        self.targ_params = [list(n.parameters()) for n in self.targ]
        self.cand_gen = torch.Generator().manual_seed(seed + 2)
        self.dtype = dtype

    def _targets_max(self, s2):
        """m_j = max over M candidates of Q_target_j(s'_j, .): list of 4 (B)."""
        cand = sample_candidates(self.cand_gen, self.dtype)  # (4, M, 2)
        m = []
        with torch.no_grad():
            for j in range(NUM_AGENTS):
                c = self.targ[j](s2[j])                      # (B x 6)
                q = c @ polynomial_basis(cand[j]).T          # (B x M)
                m.append(q.max(dim=1).values)
        return m

    def _q(self, j, s, a):
        return (self.pred[j](s[j]) * polynomial_basis(a[j])).sum(dim=1)  # (B)

    def _step(self, loss):
        for o in self.opts:
            o.zero_grad(set_to_none=True)
        loss.backward()
        for o in self.opts:
            o.step()
        with torch.no_grad():
            for tp, pp in zip(self.targ_params, self.pred_params):
                if self.foreach:
                    torch._foreach_mul_(tp, 1.0 - TAU)
                    torch._foreach_add_(tp, pp, alpha=TAU)
                else:
                    for t, p in zip(tp, pp):
                        t.mul_(1.0 - TAU).add_(p, alpha=TAU)

    def rqf_update(self, s, a, s2, r, t):
        m = self._targets_max(s2)
        with torch.no_grad():
            y = r + GAMMA * (1 - t) * sum(cw * mj for cw, mj in zip(TEAM_WEIGHTS, m))
        q_team = sum(cw * self._q(j, s, a) for j, cw in enumerate(TEAM_WEIGHTS))
        loss = ((y - q_team) ** 2).mean()
        self._step(loss)
        return loss.detach()

    def iqf_update(self, s, a, s2, r, t):
        m = self._targets_max(s2)
        losses = []
        for j in range(NUM_AGENTS):
            with torch.no_grad():
                y = r + GAMMA * (1 - t) * m[j]
            losses.append(((y - self._q(j, s, a)) ** 2).mean())
        # The agents share no parameter, so one backward of the sum gives every agent its own loss's gradient.
        self._step(sum(losses))
        return torch.stack(losses).detach()

    def parameters_flat(self):
        return torch.cat([p.detach().reshape(-1) for ps in self.pred_params + self.targ_params for p in ps])


class BatchedLearner:
    """The 4 agents' layers stacked as (4, in, out) weights and run with torch.baddbmm: 4 GEMMs per layer become
    one call. One Adam over the stacked tensors is element-for-element the same as 4 per-agent Adams."""

    name = "batched"

    def __init__(self, seed, dtype, foreach, jit=False):
        pred, targ = make_agent_nets(seed, dtype)
        self.pred_params = self._stack(pred, requires_grad=True)
        self.targ_params = self._stack(targ, requires_grad=False)
        self.opt = torch.optim.Adam(self.pred_params, lr=LR, betas=(0.9, 0.999), eps=1e-8, foreach=foreach)
        self.foreach = foreach
        self.cand_gen = torch.Generator().manual_seed(seed + 2)
        self.dtype = dtype
        self.forward = torch.jit.script(_batched_forward) if jit else _batched_forward
        if jit:
            self.name = "batched-jit"

    @staticmethod
    def _stack(nets, requires_grad):
        params = []
        linears = [[l for l in n if isinstance(l, torch.nn.Linear)] for n in nets]
        for k in range(len(linears[0])):
            w = torch.stack([ls[k].weight.detach().T for ls in linears]).contiguous()       # (4, in, out)
            b = torch.stack([ls[k].bias.detach() for ls in linears]).unsqueeze(1).contiguous()  # (4, 1, out)
            params += [w.requires_grad_(requires_grad), b.requires_grad_(requires_grad)]
        return params

    def _targets_max(self, s2):
        cand = sample_candidates(self.cand_gen, self.dtype)  # (4, M, 2)
        with torch.no_grad():
            c = self.forward(self.targ_params, s2)                                # (4, B, 6)
            q = torch.bmm(c, polynomial_basis(cand).transpose(1, 2))              # (4, B, M)
            return q.amax(dim=2)                                                  # (4, B)

    def _q(self, s, a):
        return (self.forward(self.pred_params, s) * polynomial_basis(a)).sum(dim=2)  # (4, B)

    def _step(self, loss):
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        with torch.no_grad():
            if self.foreach:
                torch._foreach_mul_(self.targ_params, 1.0 - TAU)
                torch._foreach_add_(self.targ_params, self.pred_params, alpha=TAU)
            else:
                for t, p in zip(self.targ_params, self.pred_params):
                    t.mul_(1.0 - TAU).add_(p, alpha=TAU)

    def rqf_update(self, s, a, s2, r, t):
        cw = torch.tensor(TEAM_WEIGHTS, dtype=self.dtype).unsqueeze(1)  # (4, 1)
        m = self._targets_max(s2)
        with torch.no_grad():
            y = r + GAMMA * (1 - t) * (cw * m).sum(0)
        q_team = (cw * self._q(s, a)).sum(0)
        loss = ((y - q_team) ** 2).mean()
        self._step(loss)
        return loss.detach()

    def iqf_update(self, s, a, s2, r, t):
        m = self._targets_max(s2)
        with torch.no_grad():
            y = r + GAMMA * (1 - t) * m                                           # (4, B)
        losses = ((y - self._q(s, a)) ** 2).mean(dim=1)                         # (4)
        self._step(losses.sum())
        return losses.detach()

    def parameters_flat(self):
        # Same order as LoopLearner: per role, per agent, per layer (weight as (out, in), bias).
        out = []
        for ps in (self.pred_params, self.targ_params):
            for j in range(NUM_AGENTS):
                for k in range(0, len(ps), 2):
                    out += [ps[k][j].detach().T.reshape(-1), ps[k + 1][j].detach().reshape(-1)]
        return torch.cat(out)


class VmapLearner:
    """functorch's model-ensembling recipe (the PyTorch 1.13 tutorial way of running N same-shaped models at once):
    combine_state_for_ensemble stacks the 4 nn.Sequential's parameters, functorch.vmap runs them in one call."""

    name = "vmap"

    def __init__(self, seed, dtype):
        import functorch
        pred, targ = make_agent_nets(seed, dtype)
        self.fmodel, params, _ = functorch.combine_state_for_ensemble(pred)
        _, tparams, _ = functorch.combine_state_for_ensemble(targ)
        self.pred_params = [p.detach().clone().requires_grad_(True) for p in params]
        self.targ_params = [p.detach().clone() for p in tparams]
        self.vforward = functorch.vmap(self.fmodel)
        self.opt = torch.optim.Adam(self.pred_params, lr=LR, betas=(0.9, 0.999), eps=1e-8, foreach=True)
        self.cand_gen = torch.Generator().manual_seed(seed + 2)
        self.dtype = dtype

    def _forward(self, params, x):
        return self.vforward(tuple(params), (), x)  # (4, B, 42) -> (4, B, 6)

    def _targets_max(self, s2):
        cand = sample_candidates(self.cand_gen, self.dtype)  # (4, M, 2)
        with torch.no_grad():
            c = self._forward(self.targ_params, s2)                               # (4, B, 6)
            return torch.bmm(c, polynomial_basis(cand).transpose(1, 2)).amax(dim=2)  # (4, B)

    def _q(self, s, a):
        return (self._forward(self.pred_params, s) * polynomial_basis(a)).sum(dim=2)  # (4, B)

    def _step(self, loss):
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        with torch.no_grad():
            torch._foreach_mul_(self.targ_params, 1.0 - TAU)
            torch._foreach_add_(self.targ_params, self.pred_params, alpha=TAU)

    rqf_update = BatchedLearner.rqf_update
    iqf_update = BatchedLearner.iqf_update

    def parameters_flat(self):
        out = []
        for ps in (self.pred_params, self.targ_params):
            for j in range(NUM_AGENTS):
                out += [p[j].detach().reshape(-1) for p in ps]  # per layer: weight (out, in), bias
        return torch.cat(out)


def _batched_forward(params: List[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    """(4, B, 42) -> (4, B, 6) through the stacked MLP."""
    n = len(params) // 2
    for k in range(n):
        x = torch.baddbmm(params[2 * k + 1], x, params[2 * k])
        if k < n - 1:
            x = torch.tanh(x)
    return x


FORMULATIONS = ("loop", "loop-foreach", "batched", "batched-foreach", "batched-jit", "vmap")


def make_learner(formulation, seed, dtype):
    if formulation == "loop":
        return LoopLearner(seed, dtype, foreach=False)
    if formulation == "loop-foreach":
        return LoopLearner(seed, dtype, foreach=True)
    if formulation == "batched":
        return BatchedLearner(seed, dtype, foreach=False)
    if formulation == "batched-foreach":
        return BatchedLearner(seed, dtype, foreach=True)
    if formulation == "batched-jit":
        return BatchedLearner(seed, dtype, foreach=True, jit=True)
    if formulation == "vmap":
        return VmapLearner(seed, dtype)
    raise SystemExit(f"torch_reference: unknown --formulation {formulation!r}; one of {', '.join(FORMULATIONS)}")


def flops_per_update():
    """Multiply-add FLOPs (2 m n k per GEMM) of one update; elementwise work (tanh, Adam, basis) not counted.

    Per agent: prediction forward on s (B x 42 -> 6), its backward (weight gradients of every layer, input
    gradients of every layer but the first), the target forward on s', and the (B x 6) x (6 x M) candidate
    product. RQF and IQF do the same GEMMs."""
    sizes = (OBS_DIM,) + HIDDEN + (NUM_COEFFS,)
    fwd = sum(2 * BATCH * sizes[i] * sizes[i + 1] for i in range(len(sizes) - 1))
    bwd_weights = fwd
    bwd_inputs = sum(2 * BATCH * sizes[i] * sizes[i + 1] for i in range(1, len(sizes) - 1))
    candidates = 2 * BATCH * NUM_COEFFS * NUM_CANDIDATES
    return NUM_AGENTS * (fwd + bwd_weights + bwd_inputs + fwd + candidates)


# --------------------------------------------------------------------------------------------------
# What BLAS is loaded, and does it multiply correctly.


class _DlInfo(ctypes.Structure):
    _fields_ = [("dli_fname", ctypes.c_char_p), ("dli_fbase", ctypes.c_void_p),
                ("dli_sname", ctypes.c_char_p), ("dli_saddr", ctypes.c_void_p)]


def _sgemm_provider():
    """Path of the library whose sgemm_ libtorch_cpu's GEMMs call (dlsym through libtorch_cpu's own scope)."""
    torch_cpu = next((line.split()[-1] for line in open("/proc/self/maps") if "libtorch_cpu.so" in line), None)
    if torch_cpu is None:
        return None
    addr = ctypes.cast(ctypes.CDLL(torch_cpu).sgemm_, ctypes.c_void_p).value
    info = _DlInfo()
    libdl = ctypes.CDLL(None)
    libdl.dladdr.argtypes = (ctypes.c_void_p, ctypes.POINTER(_DlInfo))
    if not libdl.dladdr(addr, ctypes.byref(info)):
        return None
    return os.path.realpath(info.dli_fname.decode())


def loaded_blas():
    """(description, openblas core name or '', openblas thread count or 0) of the BLAS torch's sgemm_ runs."""
    provider = _sgemm_provider() or "unknown"
    variant = os.path.basename(os.path.dirname(provider))
    if "openblas" not in provider:
        return f"{variant} {provider}", "", 0
    # Debian's OpenBLAS libblas.so.3 is a thin interface over the libopenblas.so.0 beside it, which holds the
    # kernels and answers which core it chose.
    mapped = {os.path.realpath(line.split()[-1]) for line in open("/proc/self/maps")
              if "/libopenblas" in line}
    same_dir = [p for p in mapped if os.path.dirname(p) == os.path.dirname(provider)]
    if not same_dir:
        return f"{variant} {provider} (its libopenblas.so.0 not found)", "", 0
    lib = ctypes.CDLL(same_dir[0])  # already mapped: dlopen returns the loaded copy
    lib.openblas_get_corename.restype = ctypes.c_char_p
    lib.openblas_get_config.restype = ctypes.c_char_p
    core = lib.openblas_get_corename().decode()
    config = lib.openblas_get_config().decode()
    threads = lib.openblas_get_num_threads()
    return f"{variant} ({config}) {same_dir[0]}", core, threads


def check_blas(dtype=torch.float32):
    """Every GEMM shape of the update (forward, both backward products, bmm, the candidate product), computed by
    torch with the loaded BLAS, against float64 sums computed by numpy.einsum (its own loops, no BLAS).

    Returns (ok, worst relative error, description of the worst case). The error of a product is
    max |C - C_ref| / max(|A| |B|) (elementwise absolute products), so a correct float32 GEMM lands near
    1e-7 * sqrt(k) and a wrong kernel at O(1)."""
    g = torch.Generator().manual_seed(12345)
    sizes = (OBS_DIM,) + HIDDEN + (NUM_COEFFS,)
    cases = []
    for i in range(len(sizes) - 1):
        k, n = sizes[i], sizes[i + 1]
        cases.append(("fwd x W^T", (BATCH, k), (n, k), "nt"))      # linear forward: x (B,k) @ W(n,k)^T
        cases.append(("bwd dY W", (BATCH, n), (n, k), "nn"))       # input gradient
        cases.append(("bwd dY^T x", (n, BATCH), (BATCH, k), "tn"))  # weight gradient dY^T (n,B) @ x (B,k)
    cases.append(("candidates", (BATCH, NUM_COEFFS), (NUM_CANDIDATES, NUM_COEFFS), "nt"))
    cases.append(("odd sizes", (37, 41), (41, 53), "nn"))  # edge handling of the kernels
    worst = (0.0, "")
    for name, sa, sb, mode in cases:
        a = torch.randn(*sa, generator=g, dtype=dtype)
        b = torch.randn(*sb, generator=g, dtype=dtype)
        if mode == "nt":
            at, bt = a, b.T
        elif mode == "tn":
            at, bt = a.T.contiguous().T, b  # a stored transposed, as autograd's grad_output^T is
        else:
            at, bt = a, b
        c = (at @ bt).double().numpy()
        a64, b64 = at.double().numpy(), bt.double().numpy()
        ref = np.einsum("ik,kj->ij", a64, b64, optimize=False)
        scale = np.einsum("ik,kj->ij", np.abs(a64), np.abs(b64), optimize=False).max()
        err = float(np.abs(c - ref).max() / scale)
        if err > worst[0] or not math.isfinite(err):
            worst = (err, f"{name} {tuple(at.shape)}x{tuple(bt.shape)}")
    # The batched formulation's bmm with all 4 agents, largest layer.
    a = torch.randn(NUM_AGENTS, BATCH, 256, generator=g, dtype=dtype)
    b = torch.randn(NUM_AGENTS, 256, 256, generator=g, dtype=dtype)
    c = torch.bmm(a, b).double().numpy()
    ref = np.einsum("bik,bkj->bij", a.double().numpy(), b.double().numpy(), optimize=False)
    scale = np.einsum("bik,bkj->bij", np.abs(a.double().numpy()), np.abs(b.double().numpy()), optimize=False).max()
    err = float(np.abs(c - ref).max() / scale)
    if err > worst[0] or not math.isfinite(err):
        worst = (err, f"bmm {tuple(a.shape)}x{tuple(b.shape)}")
    tol = 1e-5 if dtype == torch.float32 else 1e-13
    return (math.isfinite(worst[0]) and worst[0] < tol), worst[0], worst[1]


# --------------------------------------------------------------------------------------------------
# Modes.


def time_updates(learner, algo, batch, warmup, updates):
    update = learner.rqf_update if algo == "rqf" else learner.iqf_update
    for _ in range(warmup):
        update(*batch)
    times, cpu_times = [], []
    for _ in range(updates):
        t0, c0 = time.perf_counter(), time.process_time()
        update(*batch)
        times.append((time.perf_counter() - t0) * 1e3)
        cpu_times.append((time.process_time() - c0) * 1e3)
    return times, cpu_times


def run_trace(formulation, dtype, updates, seed):
    """Losses of `updates` RQF then `updates` IQF updates from the seed, and all parameters at the end of each."""
    out = {}
    for algo in ("rqf", "iqf"):
        learner = make_learner(formulation, seed, dtype)
        batch = make_batch(seed, dtype)
        update = learner.rqf_update if algo == "rqf" else learner.iqf_update
        losses = [update(*batch).double().reshape(-1).numpy() for _ in range(updates)]
        out[f"{algo}_losses"] = np.stack(losses)
        out[f"{algo}_params"] = learner.parameters_flat().double().numpy()
        out[f"{algo}_params0"] = make_learner(formulation, seed, dtype).parameters_flat().double().numpy()
    return out


def trace_error(trace, ref):
    """Largest relative loss error and parameter-change error of a trace against a reference trace."""
    loss_err = 0.0
    param_err = 0.0
    for algo in ("rqf", "iqf"):
        l, lr = trace[f"{algo}_losses"], ref[f"{algo}_losses"]
        loss_err = max(loss_err, float(np.abs(l - lr).max() / np.abs(lr).max()))
        # Compare what the updates changed, relative to how much they changed it.
        d, dr = trace[f"{algo}_params"] - ref[f"{algo}_params0"], ref[f"{algo}_params"] - ref[f"{algo}_params0"]
        param_err = max(param_err, float(np.linalg.norm(d - dr) / np.linalg.norm(dr)))
    return loss_err, param_err


def child_env(blas, coretype, blas_threads):
    env = dict(os.environ)
    d = ":".join(BLAS_DIRS[blas])
    env["LD_LIBRARY_PATH"] = d + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    else:
        env.pop("OPENBLAS_CORETYPE", None)
    env["OPENBLAS_NUM_THREADS"] = str(blas_threads)
    env["OMP_NUM_THREADS"] = str(blas_threads)
    return env


def verify(args):
    """Whole-update check: this process's float32 trace (and formulation) against a float64 trace computed by a
    child process under Debian's reference BLAS; the reference BLAS in float32 gives the error level expected
    of a correct float32 run."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        def reference(dtype, formulation):
            path = os.path.join(tmp, f"{dtype}-{formulation}.npz")
            cmd = [sys.executable, os.path.abspath(__file__), "--dump-trace", path, "--dtype", dtype, "--seed", str(args.seed),
                   "--formulation", formulation, "--trace-updates", str(args.trace_updates)]
            subprocess.run(cmd, env=child_env("reference", "", 1), check=True)
            return dict(np.load(path))
        ref64 = reference("float64", "loop")
        ref32 = reference("float32", "loop")
        mine = run_trace(args.formulation, torch.float32, args.trace_updates, args.seed)
    ref_level = trace_error(ref32, ref64)
    got = trace_error(mine, ref64)
    # A correct float32 run differs from the float64 truth by float32 rounding only: allow 10x the reference
    # BLAS's own float32 error (floor 1e-5 for losses, 1e-3 for parameter changes).
    ok = got[0] <= max(10 * ref_level[0], 1e-5) and got[1] <= max(10 * ref_level[1], 1e-3)
    return ok, got, ref_level


def sweep(args):
    """Every configuration in its own child process, all configurations once per repeat (so that the load of
    other jobs spreads over all of them); prints the table: per configuration the median over repeats of each
    run's median ms per update, wall time and process CPU time."""
    configs = []
    if args.sweep_reference:
        configs.append(("reference", "", 1, 1, "loop-foreach"))
    for blas in args.sweep_blas.split(","):
        if not os.path.isdir(BLAS_DIRS[blas][0]):
            print(f"# {blas}: {BLAS_DIRS[blas][0]} not installed, skipped", flush=True)
            continue
        if blas == "reference":
            continue
        for core in args.sweep_cores.split(","):
            for threads in args.sweep_threads.split(","):
                bt, tt = (int(x) for x in threads.split("x"))
                for form in args.sweep_formulations.split(","):
                    configs.append((blas, "" if core == "auto" else core, bt, tt, form))
    results = {}
    for rep in range(args.sweep_repeats):
        for cfg in configs:
            blas, core, bt, tt, form = cfg
            if cfg in results and results[cfg] is None:
                continue  # failed its BLAS check already
            upd = 10 if blas == "reference" else args.updates
            cmd = [sys.executable, os.path.abspath(__file__), "--updates", str(upd), "--warmup", "3",
                   "--threads", str(tt), "--formulation", form, "--algo", "both"]
            p = subprocess.run(cmd, env=child_env(blas, core, bt), capture_output=True, text=True)
            if p.returncode != 0:
                print(f"# {cfg}: exit {p.returncode}: {p.stderr.strip().splitlines()[-1:]} ", flush=True)
                results[cfg] = None
                continue
            j = json.loads(p.stdout.strip().splitlines()[-1])
            results.setdefault(cfg, []).append(j)
            print(f"# rep {rep} {blas:16s} {core or '-':10s} blas_thr={bt} torch_thr={tt} {form:16s} "
                  f"core={j['openblas_coretype'] or '-':10s} rqf {j['torch_rqf_ms_per_update']:8.2f} "
                  f"iqf {j['torch_iqf_ms_per_update']:8.2f} (cpu {j['torch_rqf_cpu_ms_per_update']:7.2f} "
                  f"{j['torch_iqf_cpu_ms_per_update']:7.2f}) check {j['blas_check_error']:.1e} "
                  f"load {os.getloadavg()[0]:.1f}", flush=True)
    print("\n| BLAS | OPENBLAS_CORETYPE (reported core) | OpenBLAS threads | torch threads | formulation |"
          " BLAS check (max rel err) | RQF ms | IQF ms | RQF CPU ms | IQF CPU ms | runs |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for cfg in configs:
        blas, core, bt, tt, form = cfg
        r = results.get(cfg)
        if not r:
            rows.append((math.inf, f"| {blas} | {core or '-'} | {bt} | {tt} | {form} | FAILED | - | - | - | - | 0 |"))
            continue
        rq = statistics.median(x["torch_rqf_ms_per_update"] for x in r)
        iq = statistics.median(x["torch_iqf_ms_per_update"] for x in r)
        rc = statistics.median(x["torch_rqf_cpu_ms_per_update"] for x in r)
        ic = statistics.median(x["torch_iqf_cpu_ms_per_update"] for x in r)
        rows.append((rc if args.sweep_sort == "cpu" else rq, f"| {blas} | {core or '-'} ({r[0]['openblas_coretype'] or '-'}) | {bt} | {tt} | {form} | "
                         f"{max(x['blas_check_error'] for x in r):.1e} | {rq:.2f} | {iq:.2f} | {rc:.2f} | {ic:.2f} "
                         f"| {len(r)} |"))
    for _, line in sorted(rows, key=lambda x: x[0]):
        print(line)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--updates", type=int, default=40, help="timed updates per algorithm (default 40)")
    p.add_argument("--warmup", type=int, default=5, help="untimed updates first (default 5)")
    p.add_argument("--algo", choices=("rqf", "iqf", "both"), default="both")
    p.add_argument("--formulation", default="loop-foreach", help="one of: " + ", ".join(FORMULATIONS))
    p.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (intra-op threads)")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--dtype", choices=("float32", "float64"), default="float32")
    p.add_argument("--dump-trace", metavar="FILE")
    p.add_argument("--trace-updates", type=int, default=5)
    p.add_argument("--verify", action="store_true")
    p.add_argument("--config-note", default="", help="free text copied into the JSON (how the wrapper chose)")
    p.add_argument("--sweep", action="store_true")
    p.add_argument("--sweep-blas", default="openblas-pthread,openblas-openmp")
    p.add_argument("--sweep-cores", default="Haswell,SkylakeX,Cooperlake,Zen",
                   help="OPENBLAS_CORETYPE values; 'auto' = unset (OpenBLAS's own detection)")
    p.add_argument("--sweep-formulations", default=",".join(FORMULATIONS))
    p.add_argument("--sweep-threads", default="1x1,1x2,2x1,2x2",
                   help="OpenBLAS threads x torch threads pairs (default 1x1,1x2,2x1,2x2)")
    p.add_argument("--sweep-repeats", type=int, default=3)
    p.add_argument("--sweep-reference", action="store_true", help="also time Debian's reference BLAS")
    p.add_argument("--sweep-sort", choices=("wall", "cpu"), default="wall",
                   help="order the table by RQF wall time or by RQF CPU time (steadier when the cores are shared)")
    args = p.parse_args()
    if args.updates < 1 or args.warmup < 0 or args.threads < 1 or args.trace_updates < 1:
        raise SystemExit("torch_reference: --updates, --threads, --trace-updates must be >= 1, --warmup >= 0")
    if args.formulation not in FORMULATIONS:
        raise SystemExit(f"torch_reference: unknown --formulation {args.formulation!r}; one of {', '.join(FORMULATIONS)}")

    if args.sweep:
        # A SIGTERM ends the sweep through an exception, so that subprocess.run also ends the running child.
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
        sweep(args)
        return 0

    torch.set_num_threads(args.threads)
    dtype = torch.float32 if args.dtype == "float32" else torch.float64
    blas, core, blas_threads = loaded_blas()
    ok, err, where = check_blas(dtype)
    print(f"torch {torch.__version__}, BLAS {blas}, OpenBLAS core {core or '-'} ({blas_threads} threads), "
          f"torch threads {torch.get_num_threads()}")
    print(f"BLAS check against float64 einsum (no BLAS): max relative error {err:.2e} ({where}) -> "
          f"{'ok' if ok else 'WRONG'}")
    if not ok:
        print(f"torch_reference: the loaded BLAS computes wrong results (core {core or '-'}, "
              f"error {err:.2e} in {where}); choose another OPENBLAS_CORETYPE", file=sys.stderr)
        return 3

    if args.dump_trace:
        np.savez(args.dump_trace, **run_trace(args.formulation, dtype, args.trace_updates, args.seed))
        return 0

    if args.verify:
        ok, got, ref_level = verify(args)
        print(f"verify {args.formulation}: {args.trace_updates} RQF + {args.trace_updates} IQF updates vs float64 "
              f"reference BLAS: loss rel err {got[0]:.2e}, parameter-change rel err {got[1]:.2e} "
              f"(reference BLAS float32: {ref_level[0]:.2e}, {ref_level[1]:.2e}) -> {'ok' if ok else 'WRONG'}")
        print(json.dumps({"verify_ok": ok, "loss_rel_err": got[0], "param_change_rel_err": got[1],
                          "reference_float32_loss_rel_err": ref_level[0],
                          "reference_float32_param_change_rel_err": ref_level[1],
                          "formulation": args.formulation, "openblas_coretype": core, "blas": blas}))
        return 0 if ok else 4

    batch = make_batch(args.seed, dtype)
    result = {}
    for algo in (("rqf", "iqf") if args.algo == "both" else (args.algo,)):
        learner = make_learner(args.formulation, args.seed, dtype)
        times, cpu_times = time_updates(learner, algo, batch, args.warmup, args.updates)
        med = statistics.median(times)
        result[algo] = med
        result[algo + "_cpu"] = statistics.median(cpu_times)
        print(f"{algo}: median {med:.2f} ms per update over {len(times)} updates after {args.warmup} warm-up "
              f"(min {min(times):.2f}, max {max(times):.2f}); CPU time of all threads, median "
              f"{result[algo + '_cpu']:.2f} ms")
    flops = flops_per_update()
    if "rqf" in result:
        print(f"FLOPs per update (GEMMs, 2mnk): {flops / 1e9:.3f} GFLOP -> {flops / result['rqf'] / 1e6:.1f} GFLOP/s")
    print(json.dumps({
        "torch_rqf_ms_per_update": result.get("rqf"),
        "torch_iqf_ms_per_update": result.get("iqf"),
        "torch_version": torch.__version__,
        "blas": blas,
        "openblas_coretype": core,
        "threads": torch.get_num_threads(),
        "openblas_threads": blas_threads,
        "formulation": args.formulation,
        "config_note": args.config_note,
        "dtype": args.dtype,
        # Process CPU time per update (all threads): less sensitive than wall time to other jobs on the cores.
        "torch_rqf_cpu_ms_per_update": result.get("rqf_cpu"),
        "torch_iqf_cpu_ms_per_update": result.get("iqf_cpu"),
        "flops_per_rqf_update": flops,
        "flops_per_iqf_update": flops,
        "blas_check_error": err,
        "updates": args.updates,
        "warmup": args.warmup,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())

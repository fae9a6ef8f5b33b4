"""Learner throughput: gradient updates per second of Agent.learn() vs the course template's style.

Side by side in one process, at the same batch size and network sizes:

- ours: ``ReplayBuffer.sample`` (numpy ring buffer, one gather per batch) + ``Agent.learn``
  (the batch standardised once, gradients through ``autograd.grad``, ``torch.optim.Adam``
  with ``fused=True``, a fused soft update);
- ours with ``LeanAdam``: the same, but each Adam step a direct call of the private
  ``torch._fused_adam_`` (the same kernel without torch.optim's bookkeeping), as agent.py
  did before: kept here only to show what the public API costs;
- ours compiled: the same, each network's forward through ``torch.compile`` (inductor,
  static shapes), to see whether fusing the small ops beats eager at these sizes;
- baseline: the course template's way: a deque of namedtuples sampled with
  ``random.sample`` and stacked sample by sample with ``np.vstack``, full backward
  passes, and a Python loop over parameters for the soft update;
- floor: the same update's matrix products alone (the forward and backward
  GEMMs of both networks, on preallocated tensors), the cost no implementation
  of this update can avoid;
- sampling alone, with goal relabelling on half of each batch (``relabel_share``
  0.5): a learning phase's batches drawn one at a time, or in one go as
  ``Agent.step`` draws them (``ReplayBuffer.sample_batches``).

Records its figures in results.json under ``speed/learner``.

    python benchmarks/bench_learner.py [--batch 128] [--updates 400] [--repeats 5] [--threads N]
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from collections import deque, namedtuple

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

import agent as A  # noqa: E402
import reacher_env  # noqa: E402
import results  # noqa: E402

S, ACT = 33, 4
Experience = namedtuple("Experience", ["state", "action", "reward", "next_state", "done"])


class TemplateLearner:
    """The course template's replay memory and learn step, on our networks."""

    def __init__(self, cfg: A.DDPGConfig, device: torch.device) -> None:
        self.cfg, self.device = cfg, device
        ref = A.Agent(S, ACT, cfg, device)  # same networks and initial weights as ours
        self.actor, self.actor_target = ref.actor, ref.actor_target
        self.critic, self.critic_target = ref.critic, ref.critic_target
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr_actor)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.lr_critic)
        self.memory: deque = deque(maxlen=cfg.buffer_size)

    def add(self, s, a, r, s2, d) -> None:
        self.memory.append(Experience(s, a, r, s2, d))

    def sample(self):
        experiences = random.sample(self.memory, k=self.cfg.batch_size)
        dev = self.device
        states = torch.from_numpy(np.vstack([e.state for e in experiences if e is not None])).float().to(dev)
        actions = torch.from_numpy(np.vstack([e.action for e in experiences if e is not None])).float().to(dev)
        rewards = torch.from_numpy(np.vstack([e.reward for e in experiences if e is not None])).float().to(dev)
        next_states = torch.from_numpy(
            np.vstack([e.next_state for e in experiences if e is not None])).float().to(dev)
        dones = torch.from_numpy(
            np.vstack([e.done for e in experiences if e is not None]).astype(np.uint8)).float().to(dev)
        return states, actions, rewards, next_states, dones

    def learn(self, experiences) -> None:
        states, actions, rewards, next_states, dones = experiences
        actions_next = self.actor_target(next_states)
        q_targets_next = self.critic_target(next_states, actions_next)
        q_targets = rewards + (self.cfg.gamma * q_targets_next * (1 - dones))
        q_expected = self.critic(states, actions)
        critic_loss = F.mse_loss(q_expected, q_targets)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        torch.nn.utils.clip_grad_norm_(self.critic.parameters(), 1)
        self.critic_opt.step()
        actions_pred = self.actor(states)
        actor_loss = -self.critic(states, actions_pred).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()
        self.soft_update(self.critic, self.critic_target)
        self.soft_update(self.actor, self.actor_target)

    def soft_update(self, local, target) -> None:
        tau = self.cfg.tau
        for target_param, local_param in zip(target.parameters(), local.parameters(), strict=True):
            target_param.data.copy_(tau * local_param.data + (1.0 - tau) * target_param.data)


class LeanAdam:
    """Adam through the private fused kernel, stepped from ``.grad``; benchmark-only (a private API)."""

    def __init__(self, params: list[torch.Tensor], lr: float, weight_decay: float = 0.0) -> None:
        self.param_groups = [{"params": list(params)}]
        self.lr, self.weight_decay = lr, weight_decay
        self.exp_avgs = [torch.zeros_like(p) for p in params]
        self.exp_avg_sqs = [torch.zeros_like(p) for p in params]
        self.steps = [torch.zeros(()) for _ in params]

    @torch.no_grad()
    def step(self) -> None:
        params = self.param_groups[0]["params"]
        torch._foreach_add_(self.steps, 1)
        torch._fused_adam_(params, [p.grad for p in params], self.exp_avgs, self.exp_avg_sqs, [], self.steps,
                           lr=self.lr, beta1=0.9, beta2=0.999, weight_decay=self.weight_decay, eps=1e-8,
                           amsgrad=False, maximize=False, grad_scale=None, found_inf=None)


def gemm_floor(cfg: A.DDPGConfig, n: int) -> float:
    """Seconds per update of the update's matrix products alone.

    Forward: target actor and critic on s', critic on (s, a), actor on s and the
    critic on (s, mu(s)). Backward: the critic's weight and input gradients and
    the actor's, as autograd would compute them.
    """
    b = cfg.batch_size
    a1, a2 = cfg.actor_units
    c1, c2 = cfg.critic_units
    r = torch.randn
    x, h_a1, h_a2 = r(b, S), r(b, a1), r(b, a2)
    h_c1, h_c2 = r(b, c1 + ACT), r(b, c2)
    wa = [r(a1, S), r(a2, a1), r(ACT, a2)]
    wc = [r(c1, S), r(c2, c1 + ACT), r(1, c2)]
    g_a = [r(b, a1), r(b, a2), r(b, ACT)]
    g_c = [r(b, c1), r(b, c2), r(b, 1)]

    def actor_fwd():
        torch.mm(x, wa[0].t())
        torch.mm(h_a1, wa[1].t())
        torch.mm(h_a2, wa[2].t())

    def critic_fwd():
        torch.mm(x, wc[0].t())
        torch.mm(h_c1, wc[1].t())
        torch.mm(h_c2, wc[2].t())

    def once():
        actor_fwd(); critic_fwd()  # noqa: E702  targets on s'
        critic_fwd()  # Q(s, a)
        torch.mm(g_c[2].t(), h_c2); torch.mm(g_c[2], wc[2])  # noqa: E702  critic backward
        torch.mm(g_c[1].t(), h_c1); torch.mm(g_c[1], wc[1])  # noqa: E702
        torch.mm(g_c[0].t(), x)
        actor_fwd(); critic_fwd()  # mu(s), Q(s, mu(s))
        torch.mm(g_c[2], wc[2]); torch.mm(g_c[1], wc[1])  # noqa: E702  dQ/da through the critic
        torch.mm(g_a[2].t(), h_a2); torch.mm(g_a[2], wa[2])  # noqa: E702  actor backward
        torch.mm(g_a[1].t(), h_a1); torch.mm(g_a[1], wa[1])  # noqa: E702
        torch.mm(g_a[0].t(), x)

    for _ in range(20):
        once()
    t0 = time.perf_counter()
    for _ in range(n):
        once()
    return (time.perf_counter() - t0) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--updates", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads (recorded under speed/learner_<N>thread; default: torch's own, "
                             "recorded under speed/learner)")
    parser.add_argument("--results", default=os.path.join(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))), "results.json"))
    args = parser.parse_args()
    if args.threads is not None:
        if args.threads < 1:
            parser.error(f"--threads must be >= 1, got {args.threads}")
        torch.set_num_threads(args.threads)
    device = torch.device("cpu")
    cfg = A.DDPGConfig.for_arms(1, "ddpg", batch_size=args.batch, buffer_size=100_000, seed=0)
    rng = np.random.default_rng(0)
    n_fill = 100_000
    data = (rng.normal(size=(n_fill, S)).astype(np.float32), rng.uniform(-1, 1, (n_fill, ACT)).astype(np.float32),
            rng.uniform(0, 0.04, n_fill), rng.normal(size=(n_fill, S)).astype(np.float32), np.zeros(n_fill, bool))

    ours = A.Agent(S, ACT, cfg, device)
    ours.memory.add(*data)
    lean = A.Agent(S, ACT, cfg, device)
    lean.memory.add(*data)
    lean.actor_optimizer = LeanAdam(lean._actor_params, cfg.lr_actor)
    lean.critic_optimizer = LeanAdam(lean._critic_params, cfg.lr_critic, cfg.weight_decay)
    compiled = A.Agent(S, ACT, cfg, device)
    compiled.memory.add(*data)
    for net in compiled._all_networks():
        net.from_standardised = torch.compile(net.from_standardised, dynamic=False)
    t0 = time.perf_counter()
    for _ in range(3):  # compiles the forward and backward graphs
        compiled.learn(compiled.memory.sample(cfg.batch_size))
    compile_seconds = time.perf_counter() - t0
    base = TemplateLearner(cfg, device)
    for i in range(n_fill):
        base.add(data[0][i], data[1][i], float(data[2][i]), data[3][i], bool(data[4][i]))
    random.seed(0)

    def run_ours():
        for _ in range(args.updates):
            ours.learn(ours.memory.sample(cfg.batch_size))

    def run_lean():
        for _ in range(args.updates):
            lean.learn(lean.memory.sample(cfg.batch_size))

    def run_compiled():
        for _ in range(args.updates):
            compiled.learn(compiled.memory.sample(cfg.batch_size))

    def run_base():
        for _ in range(args.updates):
            base.learn(base.sample())

    best = {"ours": 0.0, "lean": 0.0, "compiled": 0.0, "baseline": 0.0}
    for _ in range(args.repeats):  # interleaved, so all see the same machine load
        for name, fn in (("ours", run_ours), ("lean", run_lean), ("compiled", run_compiled), ("baseline", run_base)):
            t0 = time.perf_counter()
            fn()
            best[name] = max(best[name], args.updates / (time.perf_counter() - t0))
    floor = min(gemm_floor(cfg, args.updates) for _ in range(args.repeats))
    print(f"machine: {results.machine_info()}")
    print(f"batch {cfg.batch_size}, actor {cfg.actor_units}, critic {cfg.critic_units}, "
          f"best of {args.repeats} x {args.updates} updates")
    print(f"baseline (course template style) {best['baseline']:8.1f} updates/s "
          f"{1e3 / best['baseline']:6.2f} ms/update")
    print(f"ours (Agent.learn + sample)      {best['ours']:8.1f} updates/s {1e3 / best['ours']:6.2f} ms/update"
          f"   speed-up {best['ours'] / best['baseline']:.2f}x (target 2x)")
    print(f"ours with LeanAdam (private API) {best['lean']:8.1f} updates/s {1e3 / best['lean']:6.2f} ms/update"
          f"   {best['lean'] / best['ours']:.3f}x torch.optim.Adam(fused=True)")
    print(f"ours, networks torch.compile'd  {best['compiled']:8.1f} updates/s "
          f"{1e3 / best['compiled']:6.2f} ms/update   {best['compiled'] / best['ours']:.3f}x eager "
          f"(compiling took {compile_seconds:.0f} s)")
    print(f"matrix products alone (floor)    {1 / floor:8.1f} updates/s {1e3 * floor:6.2f} ms/update"
          f"   ours is {1e3 / best['ours'] / (1e3 * floor):.2f}x the floor")

    # Sampling alone, with relabelling: per batch (one numpy relabelling call each) vs a phase in one go.
    phase, relabel, n_phases = cfg.learn_updates, reacher_env.relabel_goals, 100
    samplers = {
        "plain, one batch at a time": lambda: [ours.memory.sample(cfg.batch_size) for _ in range(phase)],
        "relabelled, one batch at a time": lambda: [ours.memory.sample(cfg.batch_size, relabel, 0.5)
                                                    for _ in range(phase)],
        "relabelled, a phase in one go": lambda: ours.memory.sample_batches(phase, cfg.batch_size, relabel, 0.5),
    }
    per_batch = dict.fromkeys(samplers, float("inf"))
    for _ in range(args.repeats):
        for name, fn in samplers.items():
            t0 = time.perf_counter()
            for _ in range(n_phases):
                fn()
            per_batch[name] = min(per_batch[name], (time.perf_counter() - t0) / (n_phases * phase))
    print(f"sampling a batch, learning phases of {phase} batches:")
    slow = per_batch["relabelled, one batch at a time"]
    for name, t in per_batch.items():
        print(f"  {name:32s} {1e6 * t:7.1f} us/batch   {slow / t:.2f}x the per-batch relabelling")
    ms = {name: round(1e3 / rate, 2) for name, rate in best.items()}
    rows = [{"what": "ms per update (baseline: the course template's style)", "ours": ms["ours"],
             "baseline": ms["baseline"], "ratio": round(ms["baseline"] / ms["ours"], 2)},
            {"what": "ms per update (baseline: ours with the private fused Adam)", "ours": ms["ours"],
             "baseline": ms["lean"], "ratio": round(ms["lean"] / ms["ours"], 3)},
            {"what": "ms per update (baseline: ours with each network torch.compile'd)", "ours": ms["ours"],
             "baseline": ms["compiled"], "ratio": round(ms["compiled"] / ms["ours"], 2)},
            {"what": "ms per update (baseline: the matrix products alone, a floor)", "ours": ms["ours"],
             "baseline": round(1e3 * floor, 2), "ratio": round(1e3 * floor / ms["ours"], 2)},
            {"what": "us per relabelled batch, a phase in one go (baseline: one at a time)",
             "ours": round(1e6 * per_batch["relabelled, a phase in one go"], 1), "baseline": round(1e6 * slow, 1),
             "ratio": round(slow / per_batch["relabelled, a phase in one go"], 2)}]
    key = "speed/learner" if args.threads is None else f"speed/learner_{args.threads}thread"
    results.save_result(args.results, key, {"rows": rows, "batch": args.batch, "updates": args.updates,
                                                        "repeats": args.repeats, "threads": torch.get_num_threads(),
                                                        **results.provenance()})


if __name__ == "__main__":
    main()

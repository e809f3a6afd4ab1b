"""What DDPG and TD3 share: the actor, its target, the replay memory, acting, and checkpoints.

An agent's whole learning state (networks, targets, optimiser moments, replay memory, random
generators, counters) goes into one ``.npz`` through :meth:`OffPolicyAgent.save` (written to a
temporary file and renamed, so a kill never leaves a torn checkpoint) and comes back with
:meth:`OffPolicyAgent.load`. :meth:`save_actor` writes just the policy (small) with its layouts.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from agh_biped_control.rl.mlp import MLP, Adam
from agh_biped_control.rl.replay import ReplayBuffer

__all__ = ["OffPolicyAgent", "load_actor"]


class OffPolicyAgent:
    """Base of :class:`~agh_biped_control.rl.ddpg.DDPG` and :class:`~agh_biped_control.rl.td3.TD3`.

    Parameters
    ----------
    obs_dim, act_dim
        Observation and action sizes (actions in [-1, 1]).
    seed
        Seeds the initial weights, the minibatches and the exploration noise.
    hidden
        Hidden layer widths of the actor and the critic(s).
    actor_lr, critic_lr
        Adam learning rates.
    gamma
        Discount factor.
    tau
        Soft target update rate.
    batch
        Minibatch size.
    buffer
        Replay capacity in transitions.
    """

    name = "agent"

    def __init__(self, *, obs_dim: int, act_dim: int, seed: int = 0, hidden: tuple[int, ...] = (400, 300),
                 actor_lr: float = 1e-4, critic_lr: float = 1e-3, gamma: float = 0.99, tau: float = 1e-3,
                 batch: int = 128, buffer: int = 1_000_000) -> None:
        self.obs_dim, self.act_dim, self.hidden = obs_dim, act_dim, tuple(hidden)
        self.gamma, self.tau, self.batch = gamma, tau, batch
        self.rng = np.random.default_rng(seed)
        self.actor = MLP((obs_dim, *hidden, act_dim), self.rng, output="tanh")
        self.actor_target = MLP(self.actor.sizes, self.rng, output="tanh")
        self.actor_target.copy_from(self.actor)
        self.actor_opt = Adam(self.actor.params, lr=actor_lr)
        self.critic_lr = critic_lr
        self.replay = ReplayBuffer(buffer, obs_dim, act_dim)
        self.updates = 0

    def _critic(self) -> tuple[MLP, MLP, Adam]:
        net = MLP((self.obs_dim + self.act_dim, *self.hidden, 1), self.rng)
        target = MLP(net.sizes, self.rng)
        target.copy_from(net)
        return net, target, Adam(net.params, lr=self.critic_lr)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic policy's action for one observation."""
        return self.actor(np.asarray(obs, np.float32)[None, :])[0].astype(np.float64)

    def q_value(self, obs: np.ndarray) -> float:
        """The critic's estimate of ``Q(obs, act(obs))`` (the "Q0" of the learning curves)."""
        x = np.concatenate([np.asarray(obs, np.float32), self.act(obs).astype(np.float32)])[None, :]
        return float(self.critics()[0](x)[0, 0])

    def critics(self) -> list[MLP]:
        """The critic network(s)."""
        raise NotImplementedError

    def update(self) -> dict[str, float]:
        """One gradient step from a replayed minibatch."""
        raise NotImplementedError

    def _actor_step(self, obs: np.ndarray, critic: MLP) -> float:
        """Ascend ``Q(s, mu(s))``: the critic's input gradient, pushed back through the actor."""
        a = self.actor(obs)
        q = critic(np.concatenate([obs, a], axis=1))
        _, g_in = critic.backward(np.full_like(q, -1.0 / len(q)))
        grads, _ = self.actor.backward(g_in[:, self.obs_dim:])
        self.actor_opt.step(self.actor.params, grads)
        return float(-q.mean())

    @staticmethod
    def _critic_step(critic: MLP, opt: Adam, x: np.ndarray, y: np.ndarray) -> float:
        q = critic(x)
        err = q[:, 0] - y
        grads, _ = critic.backward((2.0 / len(err)) * err[:, None])
        opt.step(critic.params, grads)
        return float(np.mean(err * err))

    # --- checkpoints -------------------------------------------------------------------------
    def _nets(self) -> dict[str, tuple[MLP, Adam | None]]:
        return {"actor": (self.actor, self.actor_opt), "actor_target": (self.actor_target, None)}

    def save(self, path: str | Path, extra: dict | None = None) -> None:
        """Write the whole learning state (and ``extra``, JSON-able) atomically to ``path``."""
        arrays: dict[str, np.ndarray] = {}
        for key, (net, opt) in self._nets().items():
            for i, p in enumerate(net.params):
                arrays[f"{key}/p{i}"] = p
            if opt is not None:
                st = opt.state()
                for i, (m, v) in enumerate(zip(st["m"], st["v"], strict=True)):
                    arrays[f"{key}/m{i}"], arrays[f"{key}/v{i}"] = m, v
                arrays[f"{key}/t"] = np.array(st["t"])
        for k, v in self.replay.state().items():
            arrays[f"replay/{k}"] = v
        meta = {"algo": self.name, "obs_dim": self.obs_dim, "act_dim": self.act_dim, "hidden": list(self.hidden),
                "updates": self.updates, "rng": self.rng.bit_generator.state, "extra": extra or {}}
        arrays["meta"] = np.array(json.dumps(meta))
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)

    def load(self, path: str | Path) -> dict:
        """Restore :meth:`save`'s state; returns its ``extra``. Refuses a different algorithm or layout."""
        with np.load(path) as data:
            meta = json.loads(str(data["meta"]))
            if (meta["algo"], meta["obs_dim"], meta["act_dim"], tuple(meta["hidden"])) != (
                    self.name, self.obs_dim, self.act_dim, self.hidden):
                raise ValueError(f"checkpoint {path} is {meta['algo']} {meta['obs_dim']}->{meta['act_dim']} "
                                 f"{meta['hidden']}, not {self.name} {self.obs_dim}->{self.act_dim} "
                                 f"{list(self.hidden)}")
            for key, (net, opt) in self._nets().items():
                net.load([data[f"{key}/p{i}"] for i in range(len(net.params))])
                if opt is not None:
                    n = len(net.params)
                    opt.load({"m": [data[f"{key}/m{i}"] for i in range(n)],
                              "v": [data[f"{key}/v{i}"] for i in range(n)], "t": int(data[f"{key}/t"])})
            self.replay.load({k: data[f"replay/{k}"] for k in (*ReplayBuffer.FIELDS, "ptr")})
        self.rng.bit_generator.state = meta["rng"]
        self.updates = int(meta["updates"])
        return meta["extra"]

    def save_actor(self, path: str | Path, layout: dict) -> None:
        """Write the policy only: weights, sizes and the observation/action ``layout``."""
        arrays = {f"p{i}": p for i, p in enumerate(self.actor.params)}
        arrays["meta"] = np.array(json.dumps({"sizes": list(self.actor.sizes), "algo": self.name, **layout}))
        np.savez(Path(path), **arrays)


def load_actor(path: str | Path) -> tuple[MLP, dict]:
    """Load :meth:`OffPolicyAgent.save_actor`'s file: the actor network and its metadata (layouts)."""
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
        net = MLP(tuple(meta["sizes"]), np.random.default_rng(0), output="tanh")
        net.load([data[f"p{i}"] for i in range(len(net.params))])
    return net, meta

"""The replay buffer of MADDPG's centralised training: transitions of all agents, stored compactly.

    buffer = ReplayBuffer(capacity, obs_shape=[K, 5, h, w], state_shape=[K, 4, h, w], n_agents=M, action_dim=2)
    buffer.add(o, s, a, r, o2, s2, done, c, c2)     a batch of n transitions (leading axis n)
    batch = buffer.sample(rng, 64)                  {"o", "s", "a", "r", "o2", "s2", "d", "c", "c2"}: torch tensors
"""
from __future__ import annotations

import numpy as np
import torch


class ReplayBuffer:
    """Transitions (o, s, a, r, o', s', done) of all agents, pooled, in preallocated arrays, stored compactly.

    The agents' observations [M, K, 5, h, w] share their channels 0, 1, 4 (reconstruction, sensed cells,
    clock) with each other and with the state; only the position channels differ, and those are small
    integers (max-pooled counts). So a transition keeps the shared channels once (float32 [K, 3, h, w]),
    the agents' position channels (uint8 [M, K, 2, h, w]) and the state's (uint8 [K, h, w]): 43 kB instead
    of 197 kB per transition at M = 4, K = 4, 16 × 16 cells, rebuilt exactly by `sample` (tests/test_madp.py)."""

    SHARED = (0, 1, 4)  # observation channels common to all agents: reconstruction, sensed, clock

    def __init__(self, capacity: int, obs_shape, state_shape, n_agents: int, action_dim: int):
        k, c, h, w = obs_shape
        if c != 5 or tuple(state_shape) != (k, 4, h, w):
            raise ValueError(f"ReplayBuffer expects observations [K, 5, h, w] and state [K, 4, h, w], got "
                             f"{tuple(obs_shape)} and {tuple(state_shape)}")
        self.capacity, self.size, self.next, self.m = capacity, 0, 0, n_agents
        self.arrays = {}
        for tag in ("", "2"):
            self.arrays["shared" + tag] = np.zeros((capacity, k, 3, h, w), np.float32)
            self.arrays["opos" + tag] = np.zeros((capacity, n_agents, k, 2, h, w), np.uint8)
            self.arrays["spos" + tag] = np.zeros((capacity, k, h, w), np.uint8)
            self.arrays["c" + tag] = np.zeros((capacity, n_agents, 2), np.float32)  # UAV coordinates / grid size
        self.arrays["a"] = np.zeros((capacity, n_agents, action_dim), np.float32)
        self.arrays["r"] = np.zeros(capacity, np.float32)
        self.arrays["d"] = np.zeros(capacity, np.float32)

    @staticmethod
    def _counts(x: np.ndarray, what: str) -> np.ndarray:
        q = np.rint(x)
        if np.abs(q - x).max(initial=0) > 0 or q.min(initial=0) < 0 or q.max(initial=0) > 255:
            raise ValueError(f"{what} must hold small non-negative integers (max-pooled position counts)")
        return q.astype(np.uint8)

    def _split(self, o: np.ndarray, s: np.ndarray):
        return (o[:, 0][:, :, self.SHARED], self._counts(o[:, :, :, 2:4], "observation channels 2-3"),
                self._counts(s[:, :, 2], "state channel 2"))

    def add(self, o, s, a, r, o2, s2, done, c=None, c2=None) -> None:
        """Add a batch of n transitions (leading axis n), overwriting the oldest when full. c, c2: the UAVs'
        coordinates [n, M, 2] before and after (zeros when not given)."""
        n = len(r)
        j = (self.next + np.arange(n)) % self.capacity
        for tag, (oo, ss, cc) in (("", (o, s, c)), ("2", (o2, s2, c2))):
            shared, opos, spos = self._split(np.asarray(oo, np.float32), np.asarray(ss, np.float32))
            self.arrays["shared" + tag][j], self.arrays["opos" + tag][j], self.arrays["spos" + tag][j] = shared, opos, spos
            self.arrays["c" + tag][j] = 0.0 if cc is None else cc
        self.arrays["a"][j], self.arrays["r"][j], self.arrays["d"][j] = a, r, done
        self.next, self.size = (self.next + n) % self.capacity, min(self.size + n, self.capacity)

    def _rebuild(self, idx: np.ndarray, tag: str) -> tuple[np.ndarray, np.ndarray]:
        shared, opos = self.arrays["shared" + tag][idx], self.arrays["opos" + tag][idx].astype(np.float32)
        b, k, _, h, w = shared.shape
        common = np.broadcast_to(shared[:, None], (b, self.m, k, 3, h, w))
        o = np.concatenate([common[:, :, :, :2], opos, common[:, :, :, 2:]], axis=3)
        spos = self.arrays["spos" + tag][idx].astype(np.float32)[:, :, None]
        s = np.concatenate([shared[:, :, :2], spos, shared[:, :, 2:]], axis=2)
        return o, s

    def sample(self, rng: np.random.Generator, n: int) -> dict[str, torch.Tensor]:
        """n transitions drawn uniformly with replacement -> {"o", "s", "o2", "s2": [n, M, K, 5, h, w] /
        [n, K, 4, h, w], "a": [n, M, A], "r", "d": [n], "c", "c2": [n, M, 2]}."""
        idx = rng.integers(0, self.size, n)
        (o, s), (o2, s2) = self._rebuild(idx, ""), self._rebuild(idx, "2")
        out = {"o": o, "s": s, "o2": o2, "s2": s2, **{k: self.arrays[k][idx] for k in ("a", "r", "d", "c", "c2")}}
        return {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in out.items()}

    def state_dict(self) -> dict:
        return {"size": self.size, "next": self.next,
                "arrays": {k: torch.from_numpy(v[: self.size].copy()) for k, v in self.arrays.items()}}

    def load_state_dict(self, state: dict) -> None:
        self.size, self.next = int(state["size"]), int(state["next"])
        for k, v in state["arrays"].items():
            if k not in self.arrays or tuple(v.shape[1:]) != self.arrays[k].shape[1:] or len(v) > self.capacity:
                raise ValueError(f"replay buffer array {k!r} of shape {tuple(v.shape)} does not fit this buffer")
            self.arrays[k][: len(v)] = v.numpy()

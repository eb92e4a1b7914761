"""MADP and the MADDPG baselines: the diffusion update by hand, gradients through every denoising step,
no bootstrap past the last slot, centralised critics, and learning on a toy task with a known optimum."""
import math

import numpy as np
import pytest
import torch

from laeutils.planning.diffusion import DiffusionHead, linear_beta_schedule
from laeutils.planning.maddpg import MADDPG, MADDPGConfig, schedules
from laeutils.planning.networks import pool
from laeutils.planning.trainer import coords_of, train
from tests.configs import planner_config


def test_reverse_update_equals_eq_denoise_update_by_hand():
    head = DiffusionHead(feature_dim=3, action_dim=2, steps=3, hidden=8, final_noise=True)
    torch.manual_seed(0)
    x, h, z = torch.randn(4, 2), torch.randn(4, 3), torch.randn(4, 2)
    n = 2
    eps = head(x, h, torch.full((4,), n))
    a, ab = head.alphas[n - 1].item(), head.alphas[:n].prod().item()  # ᾱ_2 = α_1 α_2
    by_hand = (x - (1 - a) / math.sqrt(1 - ab) * eps) / math.sqrt(a) + math.sqrt(1 - a) * z
    torch.testing.assert_close(head.reverse_step(x, h, n, z), by_hand)
    assert head.alpha_bars[n - 1].item() == pytest.approx(ab, rel=1e-6)
    a1 = head.alphas[0].item()  # n = 1: with final_noise the paper's σ_1 z, without it the mean only
    eps1 = head(x, h, torch.full((4,), 1))
    mean1 = (x - (1 - a1) / math.sqrt(1 - a1) * eps1) / math.sqrt(a1)
    torch.testing.assert_close(head.reverse_step(x, h, 1, z), mean1 + math.sqrt(1 - a1) * z)
    head.final_noise = False
    torch.testing.assert_close(head.reverse_step(x, h, 1, z), mean1)


def test_the_schedule_by_hand():
    b = linear_beta_schedule(6, beta_min=0.1, beta_max=2.0)
    assert b.shape == (6,) and (b > 0).all() and (b < 1).all() and (b[1:] > b[:-1]).all()
    # β_1 = 1 − exp(−0.1/6 − 1.9·1/72) = 1 − exp(−0.0430556) = 0.0421419
    assert b[0].item() == pytest.approx(0.0421419, abs=1e-6)
    # ᾱ_T = exp(−(0.1 + 2.0)/2) = exp(−1.05) = 0.3499377
    assert torch.cumprod(1 - b, 0)[-1].item() == pytest.approx(0.3499377, abs=1e-6)


def test_gradients_reach_the_actor_through_all_denoising_steps():
    torch.manual_seed(0)
    head = DiffusionHead(feature_dim=3, action_dim=2, steps=6, hidden=8)
    calls = []
    head.net.register_forward_hook(lambda m, i, o: calls.append(o))
    for o in calls:
        o.retain_grad()
    h = torch.randn(5, 3)
    a = head.sample(h, differentiable=True)
    for o in calls:
        o.retain_grad()
    assert len(calls) == 6 and a.requires_grad and (a.abs() <= 1).all()
    a.sum().backward()
    assert all(o.grad is not None and o.grad.abs().sum() > 0 for o in calls)  # every step's ε_θ output
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in head.parameters())
    with torch.no_grad():
        assert not head.sample(h, differentiable=False).requires_grad


def test_the_diffusion_loss_is_small_for_a_perfect_noise_predictor():
    head = DiffusionHead(feature_dim=1, action_dim=1, steps=4, hidden=8)
    loss = head.loss(torch.zeros(256, 1), torch.zeros(256, 1), torch.Generator().manual_seed(0))
    assert 0.5 < loss.item() < 3  # an untrained ε_θ ≈ 0 pays E‖ε‖² ≈ 1


# --- a toy task whose optimum is known -------------------------------------------------------------
class ToyReach:
    """One agent on a 16 × 16 grid, 5 slots, moves of ±2 cells; reward = −(Chebyshev distance to a fixed
    target cell) / 8 after each move. The optimum walks straight to the target; observations mimic the
    cartography environment's channels (1: the target cell, 2: own position, 4: the clock)."""

    shape, n_uavs, n_slots, max_move, target = (16, 16), 1, 5, 2, np.array([12, 3])

    @property
    def positions(self):
        return self.pos[:, None]

    def reset(self, episodes):
        self.n, self.t = len(episodes), 0
        self.pos = np.tile([[3, 12]], (self.n, 1))
        self.errors = np.zeros((self.n, self.n_slots))
        return self.observations()

    @property
    def done(self):
        return self.t >= self.n_slots - 1

    def step(self, a):
        self.pos = np.clip(self.pos + np.rint(np.clip(a[:, 0], -1, 1) * 2).astype(int), 0, 15)
        self.t += 1
        d = np.abs(self.pos - self.target).max(1)
        self.errors[:, self.t] = d
        return self.observations(), -d / 8.0, self.done

    def observations(self):
        o = np.zeros((self.n, 1, 2, 5, 16, 16), np.float32)
        o[:, 0, :, 1, self.target[0], self.target[1]] = 1
        o[np.arange(self.n), 0, -1, 2, self.pos[:, 0], self.pos[:, 1]] = 1
        o[:, 0, -1, 4] = self.t / (self.n_slots - 1)
        return o

    def state(self):
        o = self.observations()[:, 0]
        return np.concatenate([o[:, :, :2], o[:, :, 2:3], o[:, :, 4:5]], axis=2)

    def cumulative_mse(self):
        return self.errors.sum(1)


def _final_distance(agent, env, repeats=4):
    rng = np.random.default_rng(9)
    out = []
    for _ in range(repeats):
        obs = env.reset(np.arange(4))
        while not env.done:
            obs, _, _ = env.step(agent(obs, rng))
        out.append(env.errors[:, -1].mean())
    return float(np.mean(out))


@pytest.mark.parametrize("head", ["deterministic", "diffusion"])
def test_a_tiny_run_on_the_toy_task_beats_random(head):
    cfg = planner_config(encoder="cnn", actor_head=head, diffusion_steps=3, episodes=240, n_envs=8, pool=1, width=8,
                       dim=32, hidden=64, batch_size=64, learning_starts=64, buffer_size=4000, gamma=0.9, tau=0.05,
                       lr_actor=1e-3, lr_critic=2e-3, explore_sigma=0.5, reward_scale=1.0, seed=0, updates_per_step=4,
                       reward_baseline="none", actor_starts=64)
    env = ToyReach()
    agent, log = train(env, np.arange(8), cfg, progress=False)
    random = _final_distance(lambda o, rng: rng.uniform(-1, 1, (len(o), 1, 2)), env)
    learned = _final_distance(lambda o, rng: agent.act(pool(o, 1), 0.0, rng, coords_of(env)), env)
    # the optimum reaches the target (distance 0) in 5 moves; random walks end ~8 cells away
    assert learned < 0.5 * random, (head, learned, random, log[-1])


# --- the critic ------------------------------------------------------------------------------------
def _agent(m=3):
    cfg = planner_config(encoder="attention", actor_head="diffusion", diffusion_steps=2, pool=1, width=4, dim=16,
                       hidden=16, seed=1)
    return MADDPG(cfg, (2, 5, 8, 8), (2, 4, 8, 8), m)


def _batch(b=6, m=3, done=0.0):
    g = torch.Generator().manual_seed(0)
    return {"o": torch.randn(b, m, 2, 5, 8, 8, generator=g), "s": torch.randn(b, 2, 4, 8, 8, generator=g),
            "a": torch.rand(b, m, 2, generator=g) * 2 - 1, "r": torch.randn(b, generator=g),
            "o2": torch.randn(b, m, 2, 5, 8, 8, generator=g), "s2": torch.randn(b, 2, 4, 8, 8, generator=g),
            "d": torch.full((b,), done), "c": torch.rand(b, m, 2, generator=g), "c2": torch.rand(b, m, 2, generator=g)}


def test_no_bootstrap_past_the_last_slot():
    agent = _agent()
    b = _batch(done=1.0)
    torch.testing.assert_close(agent.critic_target(b), b["r"][:, None].expand(-1, 3))
    b = _batch(done=0.0)
    assert not torch.allclose(agent.critic_target(b), b["r"][:, None].expand(-1, 3))


def test_agent_is_critic_value_depends_on_the_other_agents_actions():
    agent = _agent()
    b = _batch()
    ids = agent.ids[0].expand(6, -1)
    c = b["c"].flatten(1)
    q = agent.critic(b["s"], b["a"], ids, c)
    changed = b["a"].clone()
    changed[:, 2] = -changed[:, 2]  # agent 2 moves the other way
    assert not torch.allclose(q, agent.critic(b["s"], changed, ids, c))
    swapped = b["c"][:, [1, 0, 2]].flatten(1)  # UAVs 0 and 1 trade places: the state's summed channel cannot tell
    assert not torch.allclose(q, agent.critic(b["s"], b["a"], ids, swapped))


def test_an_update_changes_actor_and_critic_and_moves_the_targets_by_tau():
    """TD3's delay: the first update trains the critics only; the second (policy_delay 2) the actor and targets."""
    agent = _agent()
    before = [p.clone() for p in agent.actor.parameters()], [p.clone() for p in agent.critics_t.parameters()]
    first = agent.update(_batch())
    assert set(first) == {"losses/qf_loss", "losses/td_rms", "losses/qf_values", "losses/critic_grad_norm"}
    assert all(torch.equal(a, p) for a, p in zip(before[0], agent.actor.parameters()))
    out = agent.update(_batch())
    assert {"losses/actor_loss", "losses/actor_grad_norm"} <= set(out)
    assert any(not torch.equal(a, p) for a, p in zip(before[0], agent.actor.parameters()))
    assert any(not torch.equal(a, p) for a, p in zip(before[1], agent.critics_t.parameters()))
    assert len(agent.critics) == 2 and agent.updates == 2


def test_the_denoising_term_clones_what_bc_batch_returns():
    """With η > 0 the actor loss adds the DDPM head's loss on bc_batch's (o, c, a): the replayed batch by default,
    whatever a subclass returns otherwise (a teacher's moves, studies/teacher_distillation), of any batch size."""
    seen = []

    class Cloning(MADDPG):
        def bc_batch(self, batch):
            o, c, a = super().bc_batch(batch)
            seen.append((o.shape[0], torch.equal(a, batch["a"])))
            return o[:2], c[:2], torch.zeros_like(a[:2])  # clone "stay" on two states

    cfg = planner_config(encoder="attention", actor_head="diffusion", diffusion_steps=2, pool=1, width=4, dim=16,
                       hidden=16, seed=1, bc_weight=0.5)
    agent = Cloning(cfg, (2, 5, 8, 8), (2, 4, 8, 8), 3)
    agent.update(_batch())
    assert seen == []  # the first update trains the critics only (policy_delay 2)
    out = agent.update(_batch())
    assert seen == [(6, True)] and "losses/bc_loss" in out and out["losses/bc_loss"] > 0


def test_gradients_are_clipped_to_max_grad_norm():
    agent = _agent()
    agent.cfg = MADDPGConfig(**{**agent.cfg.__dict__, "max_grad_norm": 1e-3})
    agent.update(_batch())
    norm = torch.sqrt(sum((p.grad ** 2).sum() for p in agent.critics.parameters() if p.grad is not None))
    assert float(norm) == pytest.approx(1e-3, rel=1e-3)


def test_schedules_follow_the_paper():
    cfg = planner_config(episodes=2000)
    assert schedules(cfg, 0) == (cfg.explore_sigma, 1.0)
    assert schedules(cfg, 500)[0] == pytest.approx(cfg.explore_sigma_min)   # exploration decayed by episode 500
    assert schedules(cfg, 1300)[1] == pytest.approx(1.0)                    # lr decays from episode 1300 ...
    assert schedules(cfg, 1650)[1] == pytest.approx(0.5)
    assert schedules(cfg, 2000)[1] == pytest.approx(0.0)                    # ... to 0 at the end
    with pytest.raises(ValueError, match="encoder"):
        planner_config(encoder="lstm")


def test_pooling_keeps_positions_and_averages_maps():
    x = np.zeros((1, 5, 8, 8), np.float32)
    x[0, 0] = np.arange(64).reshape(8, 8)
    x[0, 2, 5, 6] = 1.0
    p = pool(x, 4)
    assert p.shape == (1, 5, 2, 2) and p[0, 2, 1, 1] == 1.0 and p[0, 2].sum() == 1.0
    assert p[0, 0, 0, 0] == pytest.approx(np.arange(64).reshape(8, 8)[:4, :4].mean())


# --- the ground-truth yardsticks -------------------------------------------------------------------
def test_one_step_oracle_takes_the_best_move_and_the_floor_is_below_it():
    from laeutils.planning.env import CartographyVecEnv
    from laeutils.planning.planners import RandomMoves, evaluate_planner
    from laeutils.planning.yardsticks import OneStepOracle, placement_floor, room_captured
    from tests.test_env import MeanOfSensed, scenarios

    maps = scenarios(e=2, n_t=3, t=2, size=16, seed=4)
    env = CartographyVecEnv(maps, MeanOfSensed(), n_uavs=1, static_spacing=None, init_positions=[[8, 8]], max_move=2,
                            uav_footprint=3, static_footprint=1, history=2, reward_offset=30.0, norm=(-70.0, 5.0))
    env.reset([0, 1])
    act = OneStepOracle().act(env, None, None)
    best = []
    for e in range(2):  # brute force: every move of the one UAV against the truth of slot 1
        errs = {}
        for dr in range(-2, 3):
            for dc in range(-2, 3):
                pos = np.array([[[8 + dr, 8 + dc]]])
                mask = env.sensing_mask(pos)
                truth = maps[e, 1][None]
                rec = MeanOfSensed().reconstruct(np.where(mask[:, None], truth, np.nan), mask)
                errs[(dr, dc)] = ((rec - truth) ** 2).mean()
        best.append(min(errs.values()))
        chosen = tuple(np.rint(act[e, 0] * 2).astype(int))
        assert errs[chosen] == pytest.approx(min(errs.values()))
    oracle = evaluate_planner(OneStepOracle(), env, [0, 1], repeats=1, progress=False)
    np.testing.assert_allclose(oracle["per_slot_mse"][0, :, 1], best, rtol=1e-5)
    floor = placement_floor(env, [0, 1], candidate_step=1, progress=False)
    assert (floor["per_slot_mse"] <= oracle["per_slot_mse"][0] + 1e-6).all()  # anywhere beats any move
    rnd = evaluate_planner(RandomMoves(), env, [0, 1], repeats=3, progress=False)["cumulative_mse_mean"]
    assert room_captured(rnd, rnd, floor["cumulative_mse_mean"]) == 0.0
    assert room_captured(rnd, floor["cumulative_mse_mean"], floor["cumulative_mse_mean"]) == 1.0


# --- the replay buffer and resumable training ------------------------------------------------------
def _cartography_env(n_uavs=2):
    from laeutils.planning.env import CartographyVecEnv
    from tests.test_env import MeanOfSensed, scenarios

    maps = scenarios(e=3, n_t=4, t=2, size=16, seed=2)
    return CartographyVecEnv(maps, MeanOfSensed(), n_uavs=n_uavs, static_spacing=8, init_positions="quadrants",
                             max_move=2, uav_footprint=3, static_footprint=1, history=2, reward_offset=30.0,
                             norm=(-70.0, 5.0))


def test_the_compact_buffer_returns_exactly_what_was_added():
    from laeutils.planning.replay import ReplayBuffer

    env = _cartography_env(n_uavs=3)
    rng = np.random.default_rng(0)
    o, s = pool(env.reset([0, 1, 2]), 4), pool(env.state(), 4)
    env.positions[:] = [[4, 4], [4, 4], [5, 5]]  # two UAVs in one cell and a third in the same pooled block
    o2, _, _ = env.step(np.zeros((3, 3, 2)))
    o2, s2 = pool(o2, 4), pool(env.state(), 4)
    buf = ReplayBuffer(8, o.shape[2:], s.shape[1:], 3, 2)
    a = rng.uniform(-1, 1, (3, 3, 2)).astype(np.float32)
    buf.add(o, s, a, np.arange(3.0), o2, s2, np.ones(3))
    got = buf.sample(np.random.default_rng(1), 16)
    idx = np.random.default_rng(1).integers(0, 3, 16)
    for key, want in (("o", o), ("s", s), ("o2", o2), ("s2", s2), ("a", a)):
        np.testing.assert_array_equal(got[key].numpy(), want[idx], err_msg=key)
    assert got["o2"][..., 3, :, :].max() >= 1  # the others' counts survive the uint8 storage
    buf.add(o, s, a, np.arange(3.0), o2, s2, np.ones(3))
    buf.add(o, s, a, np.arange(3.0), o2, s2, np.ones(3))
    assert buf.size == 8 and buf.next == 1  # 9 transitions in 8 places: the oldest overwritten
    with pytest.raises(ValueError, match="small non-negative integers"):
        buf.add(o + 0.5, s, a, np.arange(3.0), o2, s2, np.ones(3))


def _small_cfg(**kw):
    base = dict(encoder="attention", actor_head="diffusion", diffusion_steps=2, episodes=12, n_envs=2, pool=4,
                width=4, dim=8, hidden=16, batch_size=4, learning_starts=4, actor_starts=8, buffer_size=64, seed=3)
    return planner_config(**{**base, **kw})


@pytest.mark.parametrize("head", ["diffusion", "deterministic"])
def test_an_interrupted_run_resumes_bit_identically(tmp_path, head):
    from laeutils.planning.trainer import Trainer

    cfg = _small_cfg(actor_head=head)
    straight = Trainer(_cartography_env(), np.arange(3), cfg).train(progress=False)
    ckpt = tmp_path / "resume.pt"
    first = Trainer(_cartography_env(), np.arange(3), cfg).train(ckpt, checkpoint_every=2, progress=False, stop_after=3)
    assert first.iteration == 3 and ckpt.is_file()
    torch.manual_seed(1234)  # a resumed process starts with other random state: the checkpoint must restore it
    resumed = Trainer(_cartography_env(), np.arange(3), cfg).train(ckpt, checkpoint_every=2, progress=False)
    assert resumed.iteration == straight.iteration == 6
    assert [r["charts/episodic_return"] for r in resumed.log] == [r["charts/episodic_return"] for r in straight.log]
    assert [r.get("losses/qf_loss") for r in resumed.log] == [r.get("losses/qf_loss") for r in straight.log]
    for a, b in zip(straight.agent.actor.state_dict().values(), resumed.agent.actor.state_dict().values()):
        assert torch.equal(a, b)
    for a, b in zip(straight.agent.critics_t.state_dict().values(), resumed.agent.critics_t.state_dict().values()):
        assert torch.equal(a, b)


def test_a_resume_checkpoint_of_other_settings_or_corrupt_is_refused(tmp_path):
    from laeutils.core.checkpoint import CheckpointError
    from laeutils.planning.trainer import Trainer

    ckpt = tmp_path / "resume.pt"
    Trainer(_cartography_env(), np.arange(3), _small_cfg()).train(ckpt, checkpoint_every=1, progress=False, stop_after=1)
    with pytest.raises(CheckpointError, match="other settings.*gamma"):
        Trainer(_cartography_env(), np.arange(3), _small_cfg(gamma=0.5)).train(ckpt, progress=False)
    ckpt.write_bytes(ckpt.read_bytes()[:-100])
    with pytest.raises(CheckpointError, match="not a readable checkpoint|corrupt"):
        Trainer(_cartography_env(), np.arange(3), _small_cfg()).train(ckpt, progress=False)


def test_curve_rows_have_every_column_even_before_the_first_update():
    from laeutils.planning.runs import curve_rows

    log = [{"iteration": 1, "charts/episodic_return": 5.0},
           {"iteration": 2, "charts/episodic_return": 6.0, "losses/qf_loss": 0.5}]
    assert curve_rows(log) == [{"iteration": 1, "charts_episodic_return": 5.0, "losses_qf_loss": None},
                               {"iteration": 2, "charts_episodic_return": 6.0, "losses_qf_loss": 0.5}]


def test_a_resume_checkpoint_of_another_reward_is_refused_or_restarted(tmp_path):
    from laeutils.core.checkpoint import CheckpointError
    from laeutils.planning.trainer import Trainer

    ckpt, old, new = tmp_path / "resume.pt", {"reward_identity": {"sha": "a"}}, {"reward_identity": {"sha": "b"}}
    Trainer(_cartography_env(), np.arange(3), _small_cfg(), meta=old).train(ckpt, checkpoint_every=1, progress=False,
                                                                           stop_after=1)
    with pytest.raises(CheckpointError, match="other meta"):
        Trainer(_cartography_env(), np.arange(3), _small_cfg(), meta=new).train(ckpt, progress=False)
    fresh = Trainer(_cartography_env(), np.arange(3), _small_cfg(), meta=new).train(
        ckpt, checkpoint_every=1, progress=False, stop_after=1, on_mismatch="restart")
    assert fresh.iteration == 1  # started afresh, not at iteration 2
    resumed = Trainer(_cartography_env(), np.arange(3), _small_cfg(), meta=new).train(ckpt, checkpoint_every=1,
                                                                                     progress=False, stop_after=1)
    assert resumed.iteration == 2

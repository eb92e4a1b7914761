"""The critic that draws the post-move positions onto its map (studies/planner_recipe/spatial_critic.py, issue 24)."""
import numpy as np
import pytest
import torch

from laeutils.planning.maddpg import MADDPG
from studies.planner_recipe.spatial_critic import SpatialCritic, use_spatial_critic
from tests.configs import planner_config


def _critic(**kw) -> SpatialCritic:
    torch.manual_seed(0)
    args = dict(state_ch=4, history=2, n_agents=2, action_dim=2, width=4, dim=8, hidden=16, grid=(64, 64), pool=4,
                max_move=2, footprint=3)
    return SpatialCritic(**{**args, **kw})


def test_a_bump_peaks_at_the_post_move_cell():
    """Pooled cell (row 5, col 9) of a 64-cell grid pooled by 4 is centred on full-grid cell (21.5, 37.5); a UAV
    at cell (19.5, 39.5) moving (+2, −2) cells, a = (1, −1) with max_move 2, lands there: the bump is 1 at that
    pooled cell and lower at every other."""
    crit = _critic()
    coords = torch.tensor([[19.5 / 63, 39.5 / 63, 0.0, 0.0]])
    joint = torch.tensor([[[1.0, -1.0], [0.0, 0.0]]])
    b = crit.bumps(joint, coords)[0, 0]
    assert b.shape == (16, 16)
    assert b[5, 9].item() == pytest.approx(1.0, abs=1e-6)
    assert (b.flatten().argsort(descending=True)[0].item()) == 5 * 16 + 9 and b[5, 10] < 1 and b[4, 9] < 1
    # σ = max(3 / 2, 4) = 4 cells = 1 pooled cell: one pooled cell away, exp(−1/2)
    assert b[5, 10].item() == pytest.approx(np.exp(-0.5), rel=1e-4)


def test_q_depends_on_the_own_move_through_the_map():
    crit = _critic()
    s, ids = torch.randn(3, 2, 4, 16, 16), torch.eye(2)[[0, 1, 0]]
    coords = torch.rand(3, 4)
    joint = (torch.rand(3, 2, 2) * 2 - 1).requires_grad_(True)
    q = crit(s, joint, ids, coords)
    assert q.shape == (3,)
    (g,) = torch.autograd.grad(q.sum(), joint)
    assert torch.isfinite(g).all() and g.abs().sum() > 0
    with pytest.raises(ValueError, match="coordinates"):
        crit(s, joint, ids, None)


def test_the_swap_trains_and_refuses_a_trained_agent():
    cfg = planner_config(width=4, dim=8, hidden=16, pool=4)
    agent = MADDPG(cfg, obs_shape=(2, 3, 16, 16), state_shape=(2, 4, 16, 16), n_agents=2)
    use_spatial_critic(agent, (64, 64), max_move=2, footprint=3)
    assert all(isinstance(c, SpatialCritic) for c in (*agent.critics, *agent.critics_t))
    rng = np.random.default_rng(0)
    batch = {"o": torch.randn(4, 2, 2, 3, 16, 16), "s": torch.randn(4, 2, 4, 16, 16),
             "a": torch.from_numpy(rng.uniform(-1, 1, (4, 2, 2)).astype(np.float32)), "r": torch.randn(4),
             "o2": torch.randn(4, 2, 2, 3, 16, 16), "s2": torch.randn(4, 2, 4, 16, 16), "d": torch.zeros(4),
             "c": torch.rand(4, 2, 2), "c2": torch.rand(4, 2, 2)}
    before = [p.clone() for p in agent.critics.parameters()]
    out = agent.update(batch)
    assert np.isfinite(out["losses/qf_loss"]) and any((p != q).any() for p, q in zip(agent.critics.parameters(), before))
    with pytest.raises(RuntimeError, match="before training"):
        use_spatial_critic(agent, (64, 64), max_move=2, footprint=3)

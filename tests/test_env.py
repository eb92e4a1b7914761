"""Planning environment: footprints, moves, observations without ground truth, rewards, API."""
import numpy as np
import pytest

from laeutils.planning.env import CartographyParallelEnv, CartographyVecEnv, default_init_positions
from laeutils.planning.planners import GreedyInformative, Lawnmower, RandomMoves, StaticOnly, evaluate_planner
from laeutils.planning.sensors import apply_moves, footprint_mask, static_grid
from laeutils.reconstruction.api import Reconstructor


class MeanOfSensed(Reconstructor):
    name = "mean"

    def _reconstruct(self, observed, mask):
        mean = (observed * mask).sum((2, 3)) / mask.sum((2, 3))
        return np.broadcast_to(mean[..., None, None], observed.shape)


def scenarios(e=3, n_t=4, t=2, size=16, seed=0):
    rng = np.random.default_rng(seed)
    return (-70 + 5 * rng.standard_normal((e, n_t, t, size, size))).astype(np.float32)


def make_env(maps=None, **kw):
    maps = scenarios() if maps is None else maps
    kw.setdefault("static_spacing", 8)
    kw.setdefault("init_positions", [[2, 2], [2, 13]])
    for k, v in dict(max_move=2, uav_footprint=3, static_footprint=1, reward_offset=30.0, norm=(-70.0, 5.0)).items():
        kw.setdefault(k, v)
    return CartographyVecEnv(maps, MeanOfSensed(), n_uavs=len(kw["init_positions"]), history=3, **kw)


def test_static_grid_by_hand():
    cells = static_grid((64, 64), 16)
    assert cells.tolist() == [[r, c] for r in (8, 24, 40, 56) for c in (8, 24, 40, 56)]
    assert len(static_grid((64, 64), 4)) == 256 and len(static_grid((64, 64), None)) == 0
    with pytest.raises(ValueError, match="spacing"):
        static_grid((64, 64), 0)


def test_footprints_with_edges():
    m = footprint_mask(np.array([[0, 0], [5, 5]]), (8, 8), 3)
    expected = np.zeros((8, 8), bool)
    expected[0:2, 0:2] = True  # clipped at the corner: 2 x 2
    expected[4:7, 4:7] = True
    np.testing.assert_array_equal(m, expected)
    assert footprint_mask(np.array([[3, 4]]), (8, 8), 1).sum() == 1
    with pytest.raises(ValueError, match="odd"):
        footprint_mask(np.array([[3, 4]]), (8, 8), 2)


@pytest.mark.parametrize("cell", [(-5, -5), (0, -1), (8, 0), (3, 8)])
def test_footprints_refuse_cells_off_the_grid(cell):
    """A negative index once wrapped (rows 0 .. H-4 marked for (-5, -5)); off-grid cells are now refused."""
    with pytest.raises(ValueError, match="outside the 8 × 8 grid"):
        footprint_mask(np.array([cell]), (8, 8), 3)
    with pytest.raises(ValueError, match="integer"):
        footprint_mask(np.array([[1.5, 2.0]]), (8, 8), 3)


def test_footprints_equal_the_union_of_clipped_squares_in_a_batch():
    """The vectorised mask against the square-by-square definition, batched and with many positions."""
    rng = np.random.default_rng(3)
    pos = rng.integers(0, 12, (2, 3, 7, 2))
    got = footprint_mask(pos, (12, 12), 5)
    for idx in np.ndindex(2, 3):
        want = np.zeros((12, 12), bool)
        for r, c in pos[idx]:
            want[max(0, r - 2): r + 3, max(0, c - 2): c + 3] = True
        np.testing.assert_array_equal(got[idx], want)


def test_moves_are_clipped_to_two_cells_and_to_the_grid():
    pos = np.array([[[5, 5], [0, 15], [10, 10]]])
    act = np.array([[[1.0, -1.0], [-3.0, 5.0], [0.26, -0.24]]])
    new = apply_moves(pos, act, 2, (16, 16))
    assert new.tolist() == [[[7, 3], [0, 15], [11, 10]]]  # ±2 max; clipped at the edge; rint(0.52) = 1, rint(-0.48) = 0
    assert (np.abs(new - pos) <= 2).all()


def test_reward_is_30_minus_mse_and_cumulative_mse_sums_slots():
    maps = scenarios()
    env = make_env(maps)
    env.reset([0, 2])
    total = env.errors[:, 0].copy()
    rec = MeanOfSensed()
    while not env.done:
        _, reward, _ = env.step(np.full((2, 2, 2), 0.5))
        mask = env.sensing_mask(env.positions)
        truth = maps[[0, 2], env.t]
        mse = ((rec.reconstruct(np.where(mask[:, None], truth, np.nan), mask) - truth) ** 2).mean((1, 2, 3))
        np.testing.assert_allclose(reward, 30.0 - mse, rtol=1e-5)
        total += mse
    assert env.t == 3
    np.testing.assert_allclose(env.cumulative_mse(), total, rtol=1e-5)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 2, 2)))


def test_sensing_mask_is_footprints_and_static_cells():
    env = make_env()
    env.reset([0])
    m = env.last_mask[0]
    assert m[1:4, 1:4].all() and m[1:4, 12:15].all()
    assert m[4, 4] and m[12, 12]  # static grid of spacing 8 on 16 x 16: (4, 4), (4, 12), (12, 4), (12, 12)
    assert m.sum() == 9 + 9 + 4


def test_observations_contain_no_ground_truth_of_unsensed_cells():
    maps = scenarios()
    env = make_env(maps)
    obs_a = [env.reset([1])]
    acts = [np.array([[[1.0, 0.5], [-0.5, -1.0]]])] * 3
    for a in acts:
        obs_a.append(env.step(a)[0])
    changed = maps.copy()
    for t in range(maps.shape[1]):  # change the truth wherever no sensor of that slot looks
        mask = env.sensing_mask(env.trajectory[0, t][None])[0]
        changed[1, t][:, ~mask] += 17.0
    env2 = make_env(changed)
    obs_b = [env2.reset([1])] + [env2.step(a)[0] for a in acts]
    for a, b in zip(obs_a, obs_b):
        np.testing.assert_array_equal(a, b)


def test_observation_channels_and_state():
    env = make_env()
    obs = env.reset([0])
    assert obs.shape == (1, 2, 3, 5, 16, 16)
    k = 2  # the newest slot is last
    assert obs[0, 0, k, 2, 2, 2] == 1 and obs[0, 0, k, 2].sum() == 1  # own position
    assert obs[0, 0, k, 3, 2, 13] == 1 and obs[0, 0, k, 3].sum() == 1  # the other UAV
    assert (obs[0, :, :k] == 0).all()  # no slots before the episode
    assert (obs[0, :, k, 4] == 0).all()  # the clock of slot 0
    assert env.state().shape == (1, 3, 4, 16, 16)
    obs = env.step(np.zeros((1, 2, 2)))[0]
    # n_T = 4 slots: after one step the newest entry is slot 1, clock 1/3; the one before it slot 0
    np.testing.assert_allclose(obs[0, :, 2, 4], 1 / 3)
    np.testing.assert_allclose(env.state()[0, 2, 3], 1 / 3)
    assert (obs[0, :, 1, 4] == 0).all()


def test_the_horizon_is_a_termination_not_a_truncation():
    penv = CartographyParallelEnv(make_env())
    penv.reset(options={"episode": 0})
    for t in range(1, 4):
        _, _, term, trunc, infos = penv.step({a: np.zeros(2, np.float32) for a in penv.possible_agents})
        assert all(v == (t == 3) for v in term.values()) and not any(trunc.values())
        assert infos["uav_0"]["slot"] == t
    assert penv.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        penv.step({a: np.zeros(2) for a in penv.possible_agents})


def test_non_finite_actions_and_bad_episodes_are_rejected():
    env = make_env()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros((1, 2, 2)))
    for bad in ([], [-1], [0.5], [3]):
        with pytest.raises(ValueError, match="episodes"):
            env.reset(bad)
    env.reset([0, 1])
    rng = np.random.default_rng(0)
    for _ in range(5):  # NaN or inf anywhere in the batch, never a teleport
        act = rng.uniform(-1, 1, (2, 2, 2))
        act[tuple(rng.integers(0, 2, 3))] = rng.choice([np.nan, np.inf, -np.inf])
        with pytest.raises(ValueError, match="finite"):
            env.step(act)
    assert env.t == 0
    penv = CartographyParallelEnv(make_env())
    penv.reset(options={"episode": 0})
    with pytest.raises(ValueError, match="missing"):
        penv.step({"uav_0": np.zeros(2)})
    with pytest.raises(ValueError, match="unknown"):
        penv.step({"uav_0": np.zeros(2), "uav_1": np.zeros(2), "uav_9": np.zeros(2)})
    with pytest.raises(ValueError, match="episode"):
        penv.reset(options={"episode": 1.5})


def test_seeded_resets_are_reproducible_and_pettingzoo_api():
    from pettingzoo.test import parallel_api_test

    penv = CartographyParallelEnv(make_env())
    parallel_api_test(penv, num_cycles=10)
    a, _ = penv.reset(seed=3)
    b, _ = penv.reset(seed=3)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    obs, infos = penv.reset(options={"episode": 2})
    assert set(obs) == {"uav_0", "uav_1"} and infos["uav_0"]["slot"] == 0


@pytest.mark.parametrize("planner", [StaticOnly(), RandomMoves(), Lawnmower(), GreedyInformative()],
                         ids=lambda p: p.name)
def test_heuristics_respect_the_move_limit(planner):
    env = make_env(scenarios(e=2, n_t=6))
    res = evaluate_planner(planner, env, [0, 1], repeats=2, seed=1)
    steps = np.abs(np.diff(res["trajectories"], axis=2))
    assert (steps <= 2).all()
    assert res["per_slot_mse"].shape == (2, 2, 6) and res["cumulative_mse"].shape == (2, 2)
    assert res["trajectories"].min() >= 0 and res["trajectories"].max() < 16


def test_greedy_spreads_uavs_and_static_stays():
    env = make_env(init_positions=[[8, 8], [8, 8]], static_spacing=None)
    res = evaluate_planner(GreedyInformative(), env, [0], repeats=1)
    first_move = res["trajectories"][0, 0, 1]
    assert not (first_move[0] == first_move[1]).all()  # coordinated: not the same cell
    res = evaluate_planner(StaticOnly(), env, [0], repeats=1)
    assert (res["trajectories"][0, 0] == [[8, 8], [8, 8]]).all()


def test_bad_parameters():
    with pytest.raises(ValueError, match="init_positions"):
        make_env(init_positions=[[2, 2], [2, 16]])
    with pytest.raises(ValueError, match="init_positions"):
        make_env(init_positions=[[2.0, 2.0], [np.nan, 3.0]])
    with pytest.raises(ValueError, match="n_uavs"):
        CartographyVecEnv(scenarios(), MeanOfSensed(), n_uavs=2.0, static_spacing=8, init_positions=None, max_move=2,
                          uav_footprint=3, static_footprint=1, history=3, reward_offset=30.0, norm=(-70.0, 5.0))
    with pytest.raises(ValueError, match="actions"):
        env = make_env()
        env.reset([0])
        env.step(np.zeros((1, 3, 2)))
    assert default_init_positions(4, (64, 64)).tolist() == [[30, 30], [30, 34], [34, 30], [34, 34]]


def test_named_formations():
    from laeutils.planning.env import formation, init_positions_from

    assert formation("quadrants", 4, (64, 64)).tolist() == [[16, 16], [48, 48], [16, 48], [48, 16]]
    assert formation("quadrants", 2, (64, 64)).tolist() == [[16, 16], [48, 48]]  # the first M: a diagonal pair
    assert formation("corners", 4, (64, 64)).tolist() == [[1, 1], [62, 62], [1, 62], [62, 1]]
    assert formation("centre", 4, (64, 64)).tolist() == default_init_positions(4, (64, 64)).tolist()
    assert init_positions_from([[3, 4]], 1, (16, 16)).tolist() == [[3, 4]]
    with pytest.raises(ValueError, match="has 4 places, got n_uavs=5"):
        formation("quadrants", 5, (64, 64))
    with pytest.raises(ValueError, match="not one of"):
        formation("ring", 4, (64, 64))
    kw = dict(n_uavs=2, static_spacing=None, max_move=2, uav_footprint=3, static_footprint=1, history=3,
              reward_offset=30.0, norm=(-70.0, 5.0))
    env = CartographyVecEnv(scenarios(), MeanOfSensed(), init_positions="quadrants", **kw)
    assert env.init.tolist() == [[4, 4], [12, 12]]  # 16 × 16 grid, 2 UAVs
    with pytest.raises(ValueError, match="init_positions=None"):
        CartographyVecEnv(scenarios(), MeanOfSensed(), init_positions=None, **kw)


class _FlownEveryRepeat:
    """A planner as given, but marked as drawing from rng: evaluate_planner then flies every repeat."""

    uses_rng = True

    def __init__(self, planner):
        self.planner, self.name, self.slug = planner, planner.name, planner.slug

    def reset(self, env, rng):
        self.planner.reset(env, rng)

    def act(self, env, obs, rng):
        return self.planner.act(env, obs, rng)


@pytest.mark.parametrize("r_patch", [0.75, 0.0])
def test_a_planner_that_draws_nothing_is_flown_once_and_repeats_itself_exactly(params, r_patch):
    """Flying every repeat of a deterministic planner gives bit for bit the result of flying it once, under the
    RecMAE reward with and without Algorithm 1's inference patch mask: the shortcut changes no number."""
    import torch

    from laeutils.reconstruction.learned import Normaliser
    from laeutils.reconstruction.recmae import RecMAE
    from laeutils.reconstruction.recmae_fit import RecMAEReconstructor

    torch.manual_seed(0)
    rec = RecMAEReconstructor(RecMAE.from_params(params), Normaliser(-70.0, 5.0), r_patch=r_patch, batch_size=2)
    t, side = params["dataset"]["frames_per_slot"], int(params["grid"]["area_m"] / params["grid"]["cell_m"])
    maps = (-70 + 5 * np.random.default_rng(3).standard_normal((3, 3, t, side, side))).astype(np.float32)
    env = CartographyVecEnv(maps, rec, n_uavs=2, history=2, static_spacing=16, init_positions=[[5, 5], [40, 40]],
                            max_move=2, uav_footprint=3, static_footprint=1, reward_offset=30.0, norm=(-70.0, 5.0))
    for planner in (StaticOnly(), Lawnmower(), GreedyInformative()):
        assert not planner.uses_rng
        once = evaluate_planner(planner, env, [0, 1, 2], repeats=3, seed=4, progress=False)
        every = evaluate_planner(_FlownEveryRepeat(planner), env, [0, 1, 2], repeats=3, seed=4, progress=False)
        for key in ("per_slot_mse", "cumulative_mse", "trajectories"):
            np.testing.assert_array_equal(once[key], every[key], err_msg=f"{planner.name}: {key}")
        assert once["cumulative_mse_std"] == every["cumulative_mse_std"] == 0.0
    assert RandomMoves().uses_rng

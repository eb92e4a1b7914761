"""Nothing silent: corrupt data, corrupt checkpoints, diverging training, implausible inputs and
degenerate sensor layouts give a clear error or a documented, tested behaviour."""
import copy
import json
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from laeutils.core import io
from laeutils.reporting import files
from laeutils.world import dataset as D

DATA = Path(__file__).parent / "data"


# --- the dataset loader --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ds(tmp_path_factory):
    from laeutils.core.params import resolve_profile

    p = resolve_profile("smoke")
    p["dataset"].update(train_episodes=2, test_episodes=1, slots_per_episode=2)
    out = tmp_path_factory.mktemp("ds")
    for s in ("train", "test"):
        D.write_split(out, p, s, progress=False)
    return p, out


def _copy(src, dst):
    dst.mkdir(exist_ok=True)
    for f in src.iterdir():
        shutil.copy(f, dst / f.name)
    return dst


def test_random_corruptions_of_the_maps_are_caught(ds, tmp_path):
    p, out = ds
    rng = np.random.default_rng(0)
    size = (out / "train_maps.npy").stat().st_size
    for i in range(5):
        d = _copy(out, tmp_path / f"c{i}")
        with open(d / "train_maps.npy", "r+b") as f:
            f.seek(int(rng.integers(128, size - 8)))
            f.write(rng.bytes(8))
        with pytest.raises(ValueError, match="sha256"):
            D.load_split(d, "train", p)


def test_train_files_copied_over_the_test_files_are_refused(ds, tmp_path):
    p, out = ds
    d = _copy(out, tmp_path / "mixed")
    for name in ("maps", "ue_xy"):
        shutil.copy(d / f"train_{name}.npy", d / f"test_{name}.npy")
    shutil.copy(d / "train.json", d / "test.json")
    with pytest.raises(ValueError, match="split 'train', not 'test'"):
        D.load_split(d, "test", p)


def test_a_sidecar_pointing_outside_the_folder_is_refused(ds, tmp_path):
    p, out = ds
    d = _copy(out, tmp_path / "escape")
    meta = json.loads((d / "test.json").read_text())
    shutil.copy(d / "test_maps.npy", tmp_path / "elsewhere.npy")
    meta["files"]["maps"]["file"] = "../elsewhere.npy"
    (d / "test.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="outside the dataset folder"):
        D.load_split(d, "test", p)


def test_another_profiles_dataset_is_refused(ds):
    p, out = ds
    q = copy.deepcopy(p)
    q["mobility"]["turn_prob"] = 0.9
    with pytest.raises(ValueError, match="mobility.turn_prob"):
        D.load_split(out, "train", q)


def test_a_truncated_npy_names_the_file(ds, tmp_path):
    p, out = ds
    d = _copy(out, tmp_path / "trunc")
    with open(d / "test_maps.npy", "r+b") as f:
        f.truncate(1000)
    with pytest.raises(ValueError, match="test_maps.npy"):
        D.load_split(d, "test", p, verify=False)


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_bad_episode_indices(bad):
    with pytest.raises(ValueError, match="episode index"):
        D.episode_seed(0, "train", bad)


# --- strict results, atomic writes -----------------------------------------------------------------
@pytest.mark.parametrize("value", [float("nan"), float("inf"), -np.inf, np.float32("nan"), np.array([1.0, np.nan])])
def test_metrics_files_are_strict_json(tmp_path, value):
    with pytest.raises(io.NonFiniteResultError, match="rho_10/mse_db2"):
        io.save_json(tmp_path / "m.json", {"recmae": {"rho_10": {"mse_db2": value}}})
    assert not (tmp_path / "m.json").exists()


def test_tables_refuse_non_finite_values_unless_allowed(tmp_path):
    rows = [{"method": "TPS", "mse_db2": 0.5}, {"method": "AE", "mse_db2": float("nan")}]
    with pytest.raises(io.NonFiniteResultError, match=r"\[1\]/mse_db2"):
        files.save_table(rows, tmp_path / "t")
    assert not (tmp_path / "t.csv").exists()
    files.save_table(rows, tmp_path / "t", allow_nonfinite=True)
    assert "nan" in (tmp_path / "t.csv").read_text()


def test_atomic_writes_get_normal_permissions_and_clean_stale_temporaries(tmp_path):
    old = os.umask(0o022)
    try:
        io.atomic_write_text(tmp_path / "a.txt", "x")
        assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
        os.umask(0o002)
        io.atomic_write_text(tmp_path / "b.txt", "x")
        assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o664
    finally:
        os.umask(old)
    (tmp_path / ".a.txt.abc123.tmp").write_text("left by a killed save")
    (tmp_path / ".other.txt.abc.tmp").write_text("another target's")
    io.atomic_write_text(tmp_path / "a.txt", "y")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.txt.abc.tmp", "a.txt", "b.txt"]


# --- training and checkpoints ----------------------------------------------------------------------
def _tiny_fit(tmp_path, loss_value=None, epochs=2):
    from laeutils.reconstruction.training import TrainConfig, fit

    torch.manual_seed(0)
    model = torch.nn.Linear(3, 1)
    x = torch.randn(8, 3)
    cfg = TrainConfig(epochs=epochs, batch_size=4, lr=1e-2, weight_decay=0.0, warmup_epochs=0, checkpoint_every=1, seed=0,
                      precision="fp32")

    def loss_fn(m, idx, gen):
        out = m(x[idx]).pow(2).mean()
        return (out * loss_value if loss_value is not None else out), {}

    return model, fit(model, loss_fn, 8, cfg, tmp_path / "ckpt.pt", {"model": {"d": 3}}, progress=False)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_training_stops_at_the_first_non_finite_loss(tmp_path, bad):
    from laeutils.reconstruction.training import NonFiniteError

    with pytest.raises(NonFiniteError, match="epoch 1, step 1"):
        _tiny_fit(tmp_path, loss_value=bad)


def test_training_with_zero_samples_is_refused(tmp_path):
    from laeutils.reconstruction.training import TrainConfig, fit

    cfg = TrainConfig(epochs=1, batch_size=4, lr=1e-2, weight_decay=0.0, warmup_epochs=0, checkpoint_every=1, seed=0,
                      precision="fp32")
    with pytest.raises(ValueError, match="no training samples"):
        fit(torch.nn.Linear(1, 1), None, 0, cfg, tmp_path / "c.pt")


def test_random_checkpoint_corruptions_never_load_silently(tmp_path):
    """40 random 8-byte corruptions: each is refused, or (bytes the loader never reads: zip padding and
    metadata) loads exactly the original tensors and values. None loads changed weights."""
    from laeutils.core.checkpoint import CheckpointError, load_checkpoint, state_digest

    _tiny_fit(tmp_path)
    good = (tmp_path / "ckpt.pt").read_bytes()
    reference = state_digest(load_checkpoint(tmp_path / "ckpt.pt"))
    rng = np.random.default_rng(1)
    refused = 0
    for i in range(40):
        bad = bytearray(good)
        at = int(rng.integers(0, len(bad) - 8))
        bad[at:at + 8] = rng.bytes(8)
        (tmp_path / "bad.pt").write_bytes(bytes(bad))
        try:
            state = load_checkpoint(tmp_path / "bad.pt")
        except CheckpointError:
            refused += 1
        else:
            assert state_digest(state) == reference, f"corruption at byte {at} loaded changed content"
    assert refused >= 20
    (tmp_path / "empty.pt").write_bytes(b"")
    with pytest.raises(CheckpointError, match="empty"):
        load_checkpoint(tmp_path / "empty.pt")
    (tmp_path / "text.pt").write_text("not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "text.pt")
    torch.save({"weights": torch.zeros(2)}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="not a training checkpoint"):
        load_checkpoint(tmp_path / "other.pt")


def test_checkpoints_written_before_the_layout_move_still_load():
    """tests/data/legacy_*.pt were written by the code of commit 4df0e29 (flat laeutils/, no checksums)."""
    from laeutils.reconstruction.ae import AEReconstructor
    from laeutils.reconstruction.recmae_fit import RecMAEReconstructor

    obs = np.full((1, 4, 16, 16), -70.0, np.float32)
    mask = np.zeros((1, 16, 16), bool)
    mask[0, ::4, ::4] = True
    with pytest.warns(UserWarning, match="no checksum"):
        rec = RecMAEReconstructor.from_checkpoint(DATA / "legacy_recmae_checkpoint.pt", r_patch=0.75)
    assert rec.model.n_tokens == 2 * 4 * 4 and np.isfinite(rec.reconstruct(obs, mask)).all()
    with pytest.warns(UserWarning, match="no checksum"):
        ae = AEReconstructor.from_checkpoint(DATA / "legacy_ae_checkpoint.pt")
    assert np.isfinite(ae.reconstruct(obs, mask)).all()


def test_a_checkpoint_of_another_model_or_unfinished_is_refused(tmp_path):
    from laeutils.core.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
    from laeutils.reconstruction.ae import AEReconstructor
    from laeutils.reconstruction.recmae_fit import RecMAEReconstructor

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(CheckpointError, match="RecMAE"):
            RecMAEReconstructor.from_checkpoint(DATA / "legacy_ae_checkpoint.pt", r_patch=0.75)
        with pytest.raises(CheckpointError, match="completion AE"):
            AEReconstructor.from_checkpoint(DATA / "legacy_recmae_checkpoint.pt")
        state = load_checkpoint(DATA / "legacy_recmae_checkpoint.pt")
    state["epoch"] = 1  # of 2
    save_checkpoint(tmp_path / "partial.pt", state)
    with pytest.raises(CheckpointError, match="epoch 1 of 2"):
        RecMAEReconstructor.from_checkpoint(tmp_path / "partial.pt", r_patch=0.75)
    with pytest.warns(UserWarning, match="not finished"):
        RecMAEReconstructor.from_checkpoint(tmp_path / "partial.pt", r_patch=0.75, require_complete=False)


# --- the reconstruction API: implausible values, degenerate layouts --------------------------------
def _recs():
    from laeutils.reconstruction.interpolators import IDWReconstructor, NearestReconstructor, TPSReconstructor
    from laeutils.reconstruction.kriging import KrigingReconstructor

    return [KrigingReconstructor(4.0), TPSReconstructor(4.0), IDWReconstructor(4.0), NearestReconstructor(4.0)]


@pytest.mark.parametrize("value", [1e30, -1e30, 1e39, 61.0, -250.0, 3.5e38])
def test_sensed_values_outside_the_plausible_dbm_range_are_rejected(value):
    from laeutils.reconstruction.interpolators import TPSReconstructor

    obs = np.full((1, 2, 8, 8), -70.0, np.float64)
    mask = np.zeros((1, 8, 8), bool)
    mask[0, 1:7:2, 1:7:2] = True
    obs[0, 1, 3, 3] = value
    with pytest.raises(ValueError, match="plausible range"):
        TPSReconstructor(4.0).reconstruct(obs, mask)


def test_degenerate_layouts_from_the_planning_environment_reconstruct_finitely():
    """Random footprints of 1-2 UAVs with no static sensors (clusters, corners, edges) and collinear
    sensors: every classical reconstructor returns a finite map, never a crash."""
    from laeutils.planning.sensors import footprint_mask

    rng = np.random.default_rng(3)
    truth = (-70 + 5 * rng.standard_normal((1, 3, 16, 16))).astype(np.float32)
    layouts = []
    for _ in range(6):
        pos = rng.integers(0, 16, (int(rng.integers(1, 3)), 2))
        layouts.append(footprint_mask(pos[None], (16, 16), 3)[0])
    corner = np.zeros((16, 16), bool)
    corner[:2, :2] = True  # a UAV in the corner: a 2 x 2 cluster
    line = np.zeros((16, 16), bool)
    line[5, ::3] = True  # collinear sensors
    layouts += [corner, line, footprint_mask(np.array([[[0, 15]]]), (16, 16), 1)[0]]
    for mask in layouts:
        for rec in _recs():
            out = rec.reconstruct(np.where(mask, truth, np.nan), mask[None])
            assert out.shape == truth.shape and np.isfinite(out).all(), (rec.name, np.argwhere(mask).tolist())


@pytest.mark.parametrize("shape", [(0, 2, 8, 8), (1, 0, 8, 8)])
def test_empty_batches_or_frames_are_rejected(shape):
    from laeutils.reconstruction.interpolators import TPSReconstructor

    with pytest.raises(ValueError, match="empty"):
        TPSReconstructor(4.0).reconstruct(np.zeros(shape, np.float32), np.zeros((shape[0], 8, 8), bool))


def test_recmae_refuses_another_grid_than_it_was_trained_on():
    from laeutils.reconstruction.recmae_fit import RecMAEReconstructor

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = RecMAEReconstructor.from_checkpoint(DATA / "legacy_recmae_checkpoint.pt", r_patch=0.75)
    mask = np.ones((1, 32, 32), bool)
    with pytest.raises(ValueError, match="trained on"):
        rec.reconstruct(np.full((1, 4, 32, 32), -70.0, np.float32), mask)
    with pytest.raises(ValueError, match="trained on"):
        rec.reconstruct(np.full((1, 8, 16, 16), -70.0, np.float32), np.ones((1, 16, 16), bool))


def test_evaluate_planner_needs_a_repeat():
    from laeutils.planning.planners import RandomMoves, evaluate_planner

    with pytest.raises(ValueError, match="repeats"):
        evaluate_planner(RandomMoves(), None, [0], repeats=0)

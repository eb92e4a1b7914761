import numpy as np
import pytest

from laeutils.core.io import sha256_file
from laeutils.world import dataset as D


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    from laeutils.core.params import resolve_profile

    p = resolve_profile("smoke")
    p["dataset"].update(train_episodes=2, test_episodes=2, slots_per_episode=2)
    out = tmp_path_factory.mktemp("ds")
    metas = {s: D.write_split(out, p, s, progress=False) for s in ("train", "test")}
    return p, out, metas


def test_shapes_dtype_finite(tiny):
    p, out, _ = tiny
    s = D.load_split(out, "train", verify=True)
    assert s.maps.shape == (2, 2, 16, 64, 64) and s.maps.dtype == np.float32
    assert s.ue_xy.shape == (2, 32, 5, 2)
    assert np.isfinite(s.maps).all()
    assert -140 < s.maps.min() and s.maps.max() < 20  # no more than P_UE plus 10 log10(5 UEs)
    assert s.slots.shape == (4, 16, 64, 64)
    n = np.array(s.meta["n_ues"])
    assert np.all((n >= 3) & (n <= 5))
    for e, k in enumerate(n):  # UEs beyond N are NaN, the first N are real positions
        assert np.isfinite(s.ue_xy[e, :, :k]).all() and np.isnan(s.ue_xy[e, :, k:]).all()


def test_same_seed_is_byte_identical_other_seed_differs(tiny, tmp_path):
    p, out, metas = tiny
    again = D.write_split(tmp_path / "again", p, "train", progress=False)
    assert sha256_file(tmp_path / "again" / "train_maps.npy") == metas["train"]["files"]["maps"]["sha256"]
    # the whole folder, sidecar included, is byte-identical: DVC's hash of data/dataset (and so every downstream
    # stage) depends on the parameters only, not on how long the generation took
    assert sha256_file(tmp_path / "again" / "train.json") == sha256_file(out / "train.json")
    assert again["generation_time_s"] >= 0 and "generation_time_s" not in D.load_split(out, "train").meta
    p2 = {**p, "dataset": {**p["dataset"], "seed": p["dataset"]["seed"] + 1}}
    D.write_split(tmp_path / "other", p2, "train", progress=False)
    assert sha256_file(tmp_path / "other" / "train_maps.npy") != metas["train"]["files"]["maps"]["sha256"]


def test_train_and_test_share_no_seed(tiny):
    _, _, metas = tiny
    train = {tuple(s) for s in metas["train"]["episode_seeds"]}
    test = {tuple(s) for s in metas["test"]["episode_seeds"]}
    assert train.isdisjoint(test)
    a = D.load_split(tiny[1], "train").maps
    b = D.load_split(tiny[1], "test").maps
    assert not np.array_equal(a, b)


def test_episode_prefix_is_stable():
    """Adding episodes never changes the existing ones (seeds are per episode)."""
    from laeutils.core.params import resolve_profile

    p = resolve_profile("smoke")
    p["dataset"]["slots_per_episode"] = 1
    a, _, _ = D.generate_split(p, "test", n_episodes=1, progress=False)
    b, _, _ = D.generate_split(p, "test", n_episodes=2, progress=False)
    np.testing.assert_array_equal(a[0], b[0])


def test_slots_are_consecutive_frames_of_one_episode(tiny):
    s = D.load_split(tiny[1], "train")
    # the last frame of slot 0 and the first of slot 1 are one frame interval apart: highly similar maps
    gap = np.abs(s.maps[0, 0, -1] - s.maps[0, 1, 0]).mean()
    within = np.abs(s.maps[0, 0, 0] - s.maps[0, 0, 1]).mean()
    other_episode = np.abs(s.maps[0, 0, 0] - s.maps[1, 0, 0]).mean()
    assert gap < 3 * within + 0.5 and gap < other_episode


def test_corrupted_file_is_detected(tiny, tmp_path):
    import shutil

    _, out, _ = tiny
    for f in out.iterdir():
        shutil.copy(f, tmp_path / f.name)
    with open(tmp_path / "test_maps.npy", "r+b") as f:
        f.seek(-4, 2)
        f.write(b"\x00\x00\x80\x7f")
    with pytest.raises(ValueError, match="sha256"):
        D.load_split(tmp_path, "test", verify=True)
    with pytest.raises(FileNotFoundError, match="dvc repro"):
        D.load_split(tmp_path / "missing", "test")


def test_bad_split_name():
    with pytest.raises(ValueError, match="split"):
        D.episode_seed(0, "validation", 0)

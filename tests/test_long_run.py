"""The scaling study's long run (issue 44, reconstruction.scaling.train_long_run): one schedule, its weights
snapshot on the way, resumable, shipped like every run, and the verdict rows built from it."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from laeutils.core import shipped
from laeutils.core.checkpoint import CheckpointError, load_checkpoint
from laeutils.reconstruction import scaling as S


@pytest.fixture
def maps():
    return (-65 + 10 * np.random.default_rng(0).standard_normal((8, 16, 64, 64))).astype(np.float32)


def _weights(path):
    return load_checkpoint(path)["model"]


def test_snapshots_leave_the_schedule_as_an_uninterrupted_run_trains_it(params, maps, project):
    d, e = params["recmae"]["embed_dim"], 4
    one = project / "one"
    S.train_run(params, maps, one, d, e, progress=False)
    paths = S.train_long_run(params, maps, project / "data" / "recmae_scaling", d, e, [1, 2], progress=False)
    assert [p.name for p in paths] == [f"d{d}_e4_at1.pt", f"d{d}_e4_at2.pt", f"d{d}_e4.pt"]
    final, ref = _weights(paths[-1]), _weights(S.checkpoint_path(one, d, e))
    assert all(torch.equal(final[k], ref[k]) for k in ref), "snapshotting changed the run"
    for at, p in zip((1, 2), paths):
        state = load_checkpoint(p)
        assert state["epoch"] == at and state["config"]["epochs"] == e and "optimizer" not in state
        assert state["snapshot_of"] == f"d{d}_e4.pt" and shipped.finished(state)
        assert len(state["history"]) == at
    assert not torch.equal(_weights(paths[0])[next(iter(ref))], final[next(iter(ref))])


def test_a_run_past_a_missing_snapshot_is_refused_and_bad_snapshots_too(params, maps, project):
    d, folder = params["recmae"]["embed_dim"], project / "data" / "recmae_scaling"
    S.train_run(params, maps, folder, d, 4, progress=False, stop_after_epochs=3)
    with pytest.raises(CheckpointError, match="holds epoch 3, past the snapshot at epoch 2"):
        S.train_long_run(params, maps, folder, d, 4, [2], progress=False)
    for bad in ([0], [4], [5]):
        with pytest.raises(ValueError, match=r"each must be an epoch in \[1, 4\)"):
            S.train_long_run(params, maps, folder, d, 4, bad, progress=False)


def test_a_shipped_long_run_is_adopted_with_its_snapshots_without_training(params, maps, project, capsys):
    d, folder = params["recmae"]["embed_dim"], project / "data" / "recmae_scaling"
    paths = S.train_long_run(params, maps, folder, d, 3, [1], progress=False)
    saved = shipped.PATTERNS
    shipped.PATTERNS = ("recmae_scaling/*.pt",)
    try:
        assert set(shipped.freeze(project / "data", project)) == {f"recmae_scaling/{p.name}" for p in paths}
    finally:
        shipped.PATTERNS = saved
    def content(p):  # what a finished run is: its weights and history (it ships without its optimiser, shipped.LEAN)
        state = load_checkpoint(p)
        return {"model": {k: v.tolist() for k, v in state["model"].items()}, "history": state["history"],
                "epoch": state["epoch"]}

    before = {p.name: content(p) for p in paths}
    for p in paths:
        p.unlink()
    capsys.readouterr()
    again = S.train_long_run(params, maps, folder, d, 3, [1], progress=False)
    assert {p.name: content(p) for p in again} == before
    assert "optimizer" not in load_checkpoint(again[-1])
    assert capsys.readouterr().out.count("is the shipped") == 2  # the snapshot and the finished run
    state = torch.load(project / "checkpoints" / "recmae_scaling" / again[0].name, weights_only=True)
    assert "not of 'd99_e3.pt' at 1" in S._snapshot_mismatch(state, "d99_e3.pt", 1, {})


def test_the_verdict_compares_each_point_with_the_fit_and_the_references():
    laws = {(64, 0.1): S.fit_power_law([10, 100], [2.0, 1.0])}  # MSE = 2 · (E / 10)^−log10(2)
    refit = {(64, 0.1): S.fit_power_law([10, 100, 1000], [2.0, 1.0, 0.8])}
    rows = [{"epochs": 100, "of_epochs": 1000, "finished": False, "rho": 0.1, "mse_db2": 1.2, "mse_db2_std": 0.1},
            {"epochs": 1000, "of_epochs": 1000, "finished": True, "rho": 0.1, "mse_db2": 0.8, "mse_db2_std": 0.05}]
    v = S.long_run_verdict(rows, laws, refit, 64, {"Kriging": {0.1: 0.9}}, 2000)
    assert v[0]["predicted_db2"] == pytest.approx(1.0) and v[0]["below_Kriging"] is False
    assert v[1]["predicted_db2"] == pytest.approx(0.5) and v[1]["below_Kriging"] is True
    assert "refit_b" not in v[0] and v[1]["refit_epochs_to_Kriging"] == pytest.approx(refit[(64, 0.1)].crossing(0.9))
    assert v[1]["refit_at_2000_db2"] == pytest.approx(float(refit[(64, 0.1)](2000)))

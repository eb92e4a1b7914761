"""Shipped checkpoints (laeutils.core.shipped): adopted only when committed unchanged and trained with the active settings."""
from __future__ import annotations

import pytest
import torch

from laeutils.core import shipped
from laeutils.reconstruction.training import TrainConfig, fit


def _cfg(**kw):
    base = dict(epochs=3, batch_size=4, lr=1e-2, weight_decay=0.0, warmup_epochs=0, checkpoint_every=1, seed=0,
                precision="fp32")
    return TrainConfig(**{**base, **kw})


def _train(checkpoint, cfg, meta=None):
    """A tiny regression trained by `fit`; -> (model, history, number of loss evaluations)."""
    torch.manual_seed(0)
    model, x, calls = torch.nn.Linear(3, 1), torch.randn(8, 3), []

    def loss_fn(m, idx, gen):
        calls.append(1)
        return m(x[idx]).pow(2).mean(), {}

    history = fit(model, loss_fn, 8, cfg, checkpoint, meta or {"model": {"d": 3}}, progress=False)
    return model, history, len(calls)


def _shipped_project(project):
    """Train into data/m/checkpoint.pt, freeze it, and delete data/: a fresh clone's state."""
    _, history, _ = _train(project / "data" / "m" / "checkpoint.pt", _cfg())
    shipped.PATTERNS, saved = ("m/checkpoint.pt",), shipped.PATTERNS
    try:
        files = shipped.freeze(project / "data", project)
    finally:
        shipped.PATTERNS = saved
    (project / "data" / "m" / "checkpoint.pt").unlink()
    return history, files


def test_counterpart_is_the_path_below_the_innermost_data_folder(tmp_path):
    assert shipped.counterpart(tmp_path / "data" / "recmae" / "checkpoint.pt", tmp_path) == \
        tmp_path / "checkpoints" / "recmae" / "checkpoint.pt"
    assert shipped.counterpart(tmp_path / "scratch" / "data" / "planners" / "r" / "policy.pt", tmp_path) == \
        tmp_path / "checkpoints" / "planners" / "r" / "policy.pt"
    assert shipped.counterpart(tmp_path / "elsewhere" / "checkpoint.pt", tmp_path) is None


def test_a_shipped_checkpoint_with_the_same_settings_is_adopted_without_training(project, capsys):
    history, files = _shipped_project(project)
    assert list(files) == ["m/checkpoint.pt"]
    model, again, calls = _train(project / "scratch" / "data" / "m" / "checkpoint.pt", _cfg())
    assert calls == 0, "an adopted checkpoint is finished: no epoch runs"
    assert again == history
    line = "scratch/data/m/checkpoint.pt is the shipped checkpoints/m/checkpoint.pt (same settings): no training"
    assert line in capsys.readouterr().out.splitlines()


def test_a_rerun_over_an_adopted_checkpoint_prints_what_the_adoption_printed(project, capsys):
    """A second run in the same checkout finds the adopted file in place: it says the same line (so its executed
    notebook is the fresh clone's), and says nothing once the file is no longer the shipped one."""
    _shipped_project(project)
    path = project / "data" / "m" / "checkpoint.pt"
    _train(path, _cfg())
    first = capsys.readouterr().out
    _, _, calls = _train(path, _cfg())
    assert calls == 0 and capsys.readouterr().out == first and "is the shipped" in first
    state = torch.load(path, weights_only=True)
    from laeutils.core.checkpoint import save_checkpoint
    save_checkpoint(path, {**{k: v for k, v in state.items() if k != "sha256"}, "history": state["history"] + [0.0]})
    _train(path, _cfg())
    assert "is the shipped" not in capsys.readouterr().out, "a file trained here is not called the shipped one"


@pytest.mark.parametrize("change", [{"cfg": {"lr": 2e-2}}, {"cfg": {"epochs": 4}}, {"meta": {"model": {"d": 4}}}])
def test_a_shipped_checkpoint_trained_with_other_settings_is_refused(project, capsys, change):
    _shipped_project(project)
    _, history, calls = _train(project / "data" / "m" / "checkpoint.pt", _cfg(**change.get("cfg", {})), change.get("meta"))
    assert calls > 0, "trained from scratch"
    out = capsys.readouterr().out
    assert "was trained with other settings" in out and "training from scratch" in out
    key = next(iter(change.get("cfg", change.get("meta"))))
    assert f".{key}:" in out, "the message names the setting that differs"


def test_a_shipped_file_changed_after_it_was_committed_is_refused(project, capsys):
    _shipped_project(project)
    f = project / "checkpoints" / "m" / "checkpoint.pt"
    state = torch.load(f, weights_only=True)
    state["model"]["bias"] += 1.0  # a consistent, re-digested checkpoint: only the manifest can tell
    from laeutils.core.checkpoint import save_checkpoint
    save_checkpoint(f, {k: v for k, v in state.items() if k != "sha256"})
    _, _, calls = _train(project / "data" / "m" / "checkpoint.pt", _cfg())
    assert calls > 0
    assert "is not the committed file" in capsys.readouterr().out


def test_the_switch_turns_adoption_off_and_refuses_other_values(project, monkeypatch):
    _shipped_project(project)
    monkeypatch.setenv(shipped.SWITCH, "0")
    _, _, calls = _train(project / "data" / "m" / "checkpoint.pt", _cfg())
    assert calls > 0
    monkeypatch.setenv(shipped.SWITCH, "yes")
    with pytest.raises(ValueError, match="LAE_SHIPPED='yes' must be 1"):
        shipped.enabled()


def test_an_unfinished_checkpoint_is_not_shipped(project):
    from laeutils.reconstruction.training import fit as fit_

    torch.manual_seed(0)
    model, x = torch.nn.Linear(3, 1), torch.randn(8, 3)
    fit_(model, lambda m, idx, g: (m(x[idx]).pow(2).mean(), {}), 8, _cfg(), project / "data" / "m" / "checkpoint.pt",
         {}, progress=False, stop_after_epochs=1)
    shipped.PATTERNS, saved = ("m/checkpoint.pt",), shipped.PATTERNS
    try:
        with pytest.raises(ValueError, match="holds no finished file matching m/checkpoint.pt: nothing frozen"):
            shipped.freeze(project / "data", project)
    finally:
        shipped.PATTERNS = saved


def test_policy_mismatch_names_what_differs():
    from dataclasses import asdict

    from laeutils.planning.runs import policy_mismatch
    from tests.configs import planner_config

    run, cfg = {"planner": "madp", "seed": 0}, planner_config(episodes=10)
    reward = {"reward": "stage1", "checkpoint_sha256": "ab"}
    state = {"run": dict(run), "config": asdict(cfg), "reward_identity": reward, "finished": True, "episodes_done": 10}
    assert policy_mismatch(state, run, cfg, reward) is None
    assert "config.episodes: 10 shipped, 20 active" in policy_mismatch(state, run, planner_config(episodes=20), reward)
    assert "reward.checkpoint_sha256" in policy_mismatch(state, run, cfg, {**reward, "checkpoint_sha256": "cd"})
    assert "episode 10 of 10" in policy_mismatch({**state, "finished": False}, run, cfg, reward)
    # a policy saved before a field existed was trained by other code: named, never reused
    older = {**state, "config": {k: v for k, v in asdict(cfg).items() if k != "pretanh_free"}}
    assert "without ['pretanh_free']" in policy_mismatch(older, run, cfg, reward)


def test_the_committed_manifest_lists_exactly_the_shipped_files_with_their_sha256():
    from laeutils.core.io import load_json, sha256_file
    from laeutils.core.paths import project_root

    root = project_root() / shipped.FOLDER
    if not (root / shipped.MANIFEST).is_file():
        pytest.skip("no checkpoints shipped in this checkout")
    files = load_json(root / shipped.MANIFEST)["files"]
    on_disk = {p.relative_to(root).as_posix() for p in root.rglob("*") if p.suffix in (".pt", ".json")
               and p.name != shipped.MANIFEST}
    assert set(files) == on_disk
    for sub, f in files.items():
        assert sha256_file(root / sub) == f["sha256"] and (root / sub).stat().st_size == f["bytes"], sub
    assert sum(f["bytes"] for f in files.values()) <= 100e6, "the shipped checkpoints stay within 100 MB"


def test_same_compares_floats_within_the_relative_tolerance_and_the_rest_exactly():
    assert shipped.same(65.46289825, 65.46290588)  # the normaliser's mean (dBm) of two CPUs: 1.2e-7 relative
    assert shipped.same({"normaliser": {"std_db": 10.2421179}}, {"normaliser": {"std_db": 10.2421207}})
    assert not shipped.same(65.4629, 65.4629 * (1 + 1e-4))  # 10x the tolerance
    assert shipped.same(1, 1.0) and not shipped.same(1, 1 + 2e-5)
    assert not shipped.same(1, 2) and not shipped.same("a", "b")
    assert shipped.same([1.0, [2.0]], [1.0 + 1e-9, [2.0]]) and not shipped.same([1.0], [1.0, 2.0])
    assert not shipped.same([1.0], (1.0,)), "a list and a tuple differ, as they did before the tolerance"
    assert not shipped.same({"a": 1.0}, {"b": 1.0}) and not shipped.same(float("nan"), float("nan"))
    assert shipped.same(None, None) and not shipped.same(None, 0.0)


@pytest.mark.parametrize("rel, adopted", [(3e-7, True), (1e-3, False)])
def test_a_normaliser_from_another_cpu_is_the_same_setting_a_changed_one_is_not(project, capsys, rel, adopted):
    """The shipped checkpoint's normaliser differs in the last float32 digits from the one computed here (a
    dataset regenerated on another CPU): adopted, and then resumed as finished, not restarted."""
    meta = {"normaliser": {"mean_dbm": -65.46289825439453, "std_db": 10.242117881774902}}
    _, history, _ = _train(project / "data" / "m" / "checkpoint.pt", _cfg(), meta)
    shipped.PATTERNS, saved = ("m/checkpoint.pt",), shipped.PATTERNS
    try:
        shipped.freeze(project / "data", project)
    finally:
        shipped.PATTERNS = saved
    (project / "data" / "m" / "checkpoint.pt").unlink()
    here = {"normaliser": {k: v * (1 + rel) for k, v in meta["normaliser"].items()}}
    _, again, calls = _train(project / "data" / "m" / "checkpoint.pt", _cfg(), here)
    out = capsys.readouterr().out
    if adopted:
        assert calls == 0 and again == history and "is the shipped" in out
        assert "another configuration" not in out
    else:
        assert calls > 0 and "meta.normaliser:" in out and "training from scratch" in out


def test_freeze_ships_the_planning_stages_cached_results_and_they_verify(project, monkeypatch):
    from laeutils.planning.cache import Cache

    assert {"planning/*.json", "planning_settings/*.json", "ablations/*.json"} <= set(shipped.PATTERNS)
    Cache(project / "data" / "planning_settings").get({"what": "floor", "reward": "tps", "x": 1}, lambda: {"v": 3.0})
    monkeypatch.setattr(shipped, "PATTERNS", ("planning_settings/*.json",))
    (sub,) = shipped.freeze(project / "data", project)
    assert sub.startswith("planning_settings/floor-tps-") and shipped.verified(project / shipped.FOLDER / sub)


def test_a_lean_finished_run_ships_without_its_optimiser_and_is_adopted_without_training(project):
    """Issue 44: the studies' finished runs (shipped.LEAN) ship without the optimiser state, which only a resume
    needs; adopted in a fresh clone, the run is finished and trains no epoch, with the same weights and history."""
    model, history, _ = _train(project / "data" / "recmae_scaling" / "d3_e3.pt", _cfg())
    files = shipped.freeze(project / "data", project)
    shipped_file = project / shipped.FOLDER / "recmae_scaling" / "d3_e3.pt"
    state = torch.load(shipped_file, map_location="cpu", weights_only=True)
    assert "optimizer" not in state and "optimizer" in torch.load(project / "data" / "recmae_scaling" / "d3_e3.pt",
                                                                  weights_only=True)
    assert files["recmae_scaling/d3_e3.pt"]["bytes"] == shipped_file.stat().st_size and shipped.verified(shipped_file)
    again, history2, calls = _train(project / "scratch" / "data" / "recmae_scaling" / "d3_e3.pt", _cfg())
    assert calls == 0 and history2 == history
    assert all(torch.equal(a, b) for a, b in zip(model.state_dict().values(), again.state_dict().values()))


def test_an_unfinished_checkpoint_without_its_optimiser_is_refused_by_name(tmp_path):
    from laeutils.core.checkpoint import DIGEST_KEY, CheckpointError, load_checkpoint, save_checkpoint

    ckpt, model = tmp_path / "c.pt", torch.nn.Linear(3, 1)
    x = torch.randn(8, 3)

    def loss_fn(m, idx, gen):
        return m(x[idx]).pow(2).mean(), {}

    fit(model, loss_fn, 8, _cfg(), ckpt, {"model": {"d": 3}}, progress=False, stop_after_epochs=2)  # interrupted
    state = load_checkpoint(ckpt)
    save_checkpoint(ckpt, {k: v for k, v in state.items() if k not in ("optimizer", DIGEST_KEY)})
    with pytest.raises(CheckpointError, match=r"c.pt holds epoch 2 of 3 but no optimiser state"):
        fit(model, loss_fn, 8, _cfg(), ckpt, {"model": {"d": 3}}, progress=False)

"""Nothing silent, round 3 (issue 41): the shipped set, the caches on another CPU, the pool, verify, status, the
environment and io. Each case gives a clear error naming the file, key or value, or (a cache) recomputes and says so;
nothing shipped is deleted that is not replaced."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from laeutils.core import io, shipped
from laeutils.core.params import ParamError
from laeutils.planning import cache as C
from laeutils.planning.cache import Cache
from laeutils.reporting import files


def _maps(seed=0, e=2, n_t=3):
    return (-80 + 5 * np.random.default_rng(seed).standard_normal((e, n_t, 2, 8, 8))).astype(np.float32)


# --- 1. every maps fingerprint matched within the tolerance: the open loop's search maps on another CPU ------------
def test_search_maps_that_differ_in_their_last_digits_still_hit_the_cache(tmp_path):
    maps, search = _maps(), _maps(seed=3)
    spec = {"what": "open_loop", "reward": "stage1", "maps": C.maps_fingerprint(maps),
            "search_maps": C.maps_fingerprint(search)}
    Cache(tmp_path).get(spec, lambda: {"v": 1.0})
    nudged = {**spec, "search_maps": C.maps_fingerprint(search * np.float32(1 + 1e-7)),
              "maps": C.maps_fingerprint(maps * np.float32(1 + 1e-7))}
    again = Cache(tmp_path)
    assert again.get(nudged, lambda: pytest.fail("recomputed: a fingerprint named the file")) == {"v": 1.0}
    assert (again.hits, again.misses) == (1, 0)


def test_a_miss_says_which_field_differs_from_the_nearest_shipped_result(tmp_path, capsys):
    spec = {"what": "oracle", "reward": "tps", "planning": {"max_move": 2, "n_uavs": 4}, "maps": C.maps_fingerprint(_maps())}
    Cache(tmp_path / "ship").get(spec, lambda: {"v": 1.0})
    other = {**spec, "planning": {"max_move": 3, "n_uavs": 4}}
    cache = Cache(tmp_path / "own", shipped_folders=[tmp_path / "ship"])
    monkey_verified = shipped.verified
    shipped.verified = lambda f: True  # the folder stands for checkpoints/ (its manifest is not the point here)
    try:
        assert cache.get(other, lambda: {"v": 2.0}) == {"v": 2.0}
    finally:
        shipped.verified = monkey_verified
    out = capsys.readouterr().out
    assert "nearest shipped" in out and "planning.max_move: 2 stored, 3 now" in out and "n_uavs" not in out


# --- 2. freeze never loses the shipped set ---------------------------------------------------------------------------
def _shipped_set(project):
    """checkpoints/ holding one finished cached result of planning/, with its manifest."""
    Cache(project / "data" / "planning").get({"what": "floor", "reward": "tps", "x": 1}, lambda: {"v": 3.0})
    files = shipped.freeze(project / "data", project)
    return files, project / shipped.FOLDER


@pytest.mark.parametrize("data", ["dta", "empty"])
def test_freeze_of_a_missing_or_empty_folder_refuses_and_deletes_nothing(project, data):
    files, ship = _shipped_set(project)
    before = {p: p.read_bytes() for p in ship.rglob("*") if p.is_file()}
    (project / "empty").mkdir()
    with pytest.raises((FileNotFoundError, ValueError), match=f"--data {data} .*nothing frozen, checkpoints/ unchanged"):
        shipped.freeze(project / data, project)
    assert {p: p.read_bytes() for p in ship.rglob("*") if p.is_file()} == before


def test_freeze_keeps_a_shipped_file_that_data_no_longer_holds_unless_pruned(project):
    files, ship = _shipped_set(project)
    (old,) = files
    shutil.rmtree(project / "data" / "planning")
    Cache(project / "data" / "ablations").get({"what": "random", "reward": "tps", "x": 2}, lambda: {"v": 4.0})
    kept = shipped.freeze(project / "data", project)
    assert old in kept and (ship / old).is_file() and len(kept) == 2
    assert json.loads((ship / shipped.MANIFEST).read_text())["files"][old] == files[old]
    pruned = shipped.freeze(project / "data", project, prune=True)
    assert old not in pruned and not (ship / old).exists() and len(pruned) == 1
    assert not (project / f".{shipped.FOLDER}.staging").exists()


# --- 3. a warm-up threshold the replay buffer never reaches --------------------------------------------------------
@pytest.mark.parametrize("key", ["actor_starts", "learning_starts"])
def test_a_warm_up_beyond_the_buffer_is_refused_in_the_file_and_in_the_dataclass(params, key):
    from laeutils.core.params import validate
    from tests.configs import planner_config

    params["planner_training"][key] = params["planner_training"]["buffer_size"] + 1
    with pytest.raises(ParamError, match=f"'planner_training.{key}' = .*at most planner_training.buffer_size"):
        validate(params)
    with pytest.raises(ParamError, match=f"'planner_training.{key}'"):
        planner_config(**{"learning_starts": 0, "actor_starts": 0, key: 101, "buffer_size": 100})


# --- 4, 9, 10. strict reading: NaN, a truncated file, a malformed manifest ------------------------------------------
def test_a_json_file_holding_nan_or_truncated_is_refused_naming_it(tmp_path):
    (tmp_path / "nan.json").write_text('{"result": {"mse_db2": NaN}}')
    (tmp_path / "cut.json").write_text('{"result": {"mse_db2": 1.')
    for name in ("nan.json", "cut.json"):
        with pytest.raises(io.UnreadableFileError, match=name):
            io.load_json(tmp_path / name)


def test_a_cached_result_holding_nan_or_truncated_is_recomputed_saying_so(tmp_path, capsys):
    spec = {"what": "random", "reward": "tps", "x": 1}
    cache = Cache(tmp_path)
    cache.get(spec, lambda: {"v": 1.0})
    (f,) = tmp_path.glob("*.json")
    for text in (f.read_text().replace("1.0", "NaN"), f.read_text()[:40]):
        f.write_text(text)
        assert Cache(tmp_path).get(spec, lambda: {"v": 2.0}) == {"v": 2.0}
        assert f"{f.name} is unreadable" in capsys.readouterr().out and json.loads(f.read_text())["result"] == {"v": 2.0}


@pytest.mark.parametrize("text, why", [('{"files": {', "not readable"), ('{"about": 1}', "no 'files' object"),
                                       ('{"files": {"recmae/checkpoint.pt": "abc"}}', "the entry of 'recmae/checkpoint.pt'")])
def test_a_malformed_manifest_is_named_with_what_is_wrong(project, text, why):
    (project / shipped.FOLDER).mkdir()
    (project / shipped.FOLDER / shipped.MANIFEST).write_text(text)
    with pytest.raises(shipped.ManifestError, match=f"checkpoints/MANIFEST.json.*{why}"):
        shipped.verified(project / shipped.FOLDER / "recmae" / "checkpoint.pt")


# --- 5. one normalisation for the key and the file: numpy scalars -----------------------------------------------------
def test_a_spec_holding_numpy_scalars_is_reused(tmp_path):
    spec = {"what": "random", "reward": "tps", "repeats": np.int64(3), "ratio": np.float32(0.5), "cells": (1, 2)}
    Cache(tmp_path).get(spec, lambda: {"v": 1.0})
    again = Cache(tmp_path)
    assert again.get({**spec, "repeats": 3, "ratio": 0.5, "cells": [1, 2]}, lambda: pytest.fail("recomputed")) == {"v": 1.0}
    assert again.get(spec, lambda: pytest.fail("recomputed")) == {"v": 1.0} and again.hits == 2
    assert io.plain({"a": np.int64(3), "b": (np.float64(1.5),)}) == {"a": 3, "b": [1.5]}


# --- 6. the environment refuses NaN maps and a NaN reward offset ---------------------------------------------------
def _env(maps, **kw):
    from laeutils.planning.env import CartographyVecEnv

    class Identity:
        def reconstruct(self, observed, mask):
            return observed

    base = dict(n_uavs=1, static_spacing=None, init_positions=[[1, 1]], max_move=1, uav_footprint=1, static_footprint=1,
                history=1, reward_offset=30.0, norm=(-80.0, 5.0))
    return CartographyVecEnv(maps, Identity(), **{**base, **kw})


def test_the_environment_refuses_nan_maps_and_a_nan_reward_offset():
    maps = _maps()
    maps[1, 2, 0, 3, 4] = np.nan
    with pytest.raises(ValueError, match=r"1 non-finite cells \(the first at \[E, n_T, T, H, W\] = \[1, 2, 0, 3, 4\]\)"):
        _env(maps)
    with pytest.raises(ParamError, match="'planning.reward_offset' = nan"):
        _env(_maps(), reward_offset=float("nan"))
    with pytest.raises(ParamError, match="'planning.max_move' = 0"):
        _env(_maps(), max_move=0)
    assert _env(_maps(), n_uavs=np.int64(1)).n_uavs == 1, "a numpy integer is an integer"


# --- 7. a policy saved by other code: a field of an experiment that left the package, or one added since ---------
def test_a_saved_config_with_other_fields_than_today_is_refused_by_name():
    from dataclasses import asdict

    from laeutils.core.checkpoint import CheckpointError
    from laeutils.planning.trainer import saved_config
    from tests.configs import planner_config

    today = asdict(planner_config())
    assert saved_config(today) == today
    with pytest.raises(CheckpointError, match=r"fields MADDPGConfig lacks: \['critic'\].*retrain it"):
        saved_config({**today, "critic": "mlp"})
    with pytest.raises(CheckpointError, match=r"without \['pretanh_free'\]"):
        saved_config({k: v for k, v in today.items() if k != "pretanh_free"})


def test_every_shipped_policy_holds_today_s_config_fields():
    """The shipped policies were re-saved with today's fields (studies/rekey_code_digest/resave_policies.py), so
    the trainer reads them with no shim for fields added or removed since they were trained."""
    import torch

    from laeutils.planning.trainer import saved_config

    policies = sorted((Path(__file__).parent.parent / "checkpoints" / "planners").glob("*/policy.pt"))
    assert len(policies) >= 20
    for pt in policies:
        saved_config(torch.load(pt, map_location="cpu", weights_only=True)["config"])


# --- 8. a file the manifest lists but that is missing -----------------------------------------------------------------
def test_a_listed_but_missing_shipped_checkpoint_is_named_before_training(project, capsys):
    from laeutils.reconstruction.training import TrainConfig, fit

    (project / shipped.FOLDER).mkdir()
    (project / shipped.FOLDER / shipped.MANIFEST).write_text(json.dumps(
        {"files": {"m/checkpoint.pt": {"sha256": "0" * 64, "bytes": 10}}}))
    cfg = TrainConfig(epochs=1, batch_size=4, lr=1e-2, weight_decay=0.0, warmup_epochs=0, checkpoint_every=1, seed=0,
                      precision="fp32")
    model, x = torch.nn.Linear(3, 1), torch.randn(8, 3)
    fit(model, lambda m, idx, g: (m(x[idx]).pow(2).mean(), {}), 8, cfg, project / "data" / "m" / "checkpoint.pt",
        {}, progress=False)
    out = capsys.readouterr().out
    assert "checkpoints/m/checkpoint.pt is listed in checkpoints/MANIFEST.json but missing" in out


# --- 11. the pool given a job its profile does not define ----------------------------------------------------------
def test_the_pool_refuses_an_unknown_planner_run_by_name_before_starting(params, tmp_path):
    from laeutils.pipeline import pool

    with pytest.raises(ValueError, match=r"'no-such-run' is not an entry of planner_runs"):
        pool.run_all(params, [("planner", "no-such-run")], tmp_path, tmp_path)
    with pytest.raises(ValueError, match="expected a Job or a key whose first item is one of"):
        pool.run_all(params, [("trainer", "x")], tmp_path, tmp_path)


# --- 12. verify: a metrics file that is not JSON, an unknown ref ------------------------------------------------------
def test_verify_names_a_metrics_file_that_is_not_json_and_an_unknown_ref(tmp_path, capsys):
    from laeutils.pipeline import verify

    (tmp_path / "new").mkdir()
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "a.json").write_text('{"x": 1}')
    (tmp_path / "new" / "a.json").write_text('{"x": 1')
    assert verify.main(["--committed", str(tmp_path / "old"), "--results", str(tmp_path / "new")]) == 2
    assert "a.json is not valid strict JSON" in capsys.readouterr().err
    assert verify.main(["--committed", "git:no-such-ref-41", "--results", str(tmp_path / "old")]) == 2
    assert "git:no-such-ref-41: no such commit" in capsys.readouterr().err


# --- 13. status: text before DVC's JSON ----------------------------------------------------------------------------
def test_status_reads_dvc_json_after_a_warning_and_names_text_without_it():
    from laeutils.pipeline.status import dvc_json

    assert dvc_json('WARNING: something\n{"dataset": [{"changed deps": {}}]}') == {"dataset": [{"changed deps": {}}]}
    assert dvc_json("") == {}
    with pytest.raises(ValueError, match="printed no JSON object.*'ERROR: failed'"):
        dvc_json("ERROR: failed")


# --- 14. save_table checks every row before writing ----------------------------------------------------------------
def test_save_table_with_a_row_missing_a_column_writes_nothing(tmp_path):
    with pytest.raises(ValueError, match=r"row 1 lacks \['b'\]"):
        files.save_table([{"a": 1, "b": 2}, {"a": 3}], tmp_path / "t")
    assert list(tmp_path.iterdir()) == []


# --- 15, 16. degenerate inputs to the diagnostics and the thread count ---------------------------------------------
def test_rollout_stats_of_no_slots_and_configure_with_a_bool_are_refused():
    from laeutils.pipeline import runtime
    from laeutils.planning.diagnostics import rollout_stats

    empty = np.zeros((0, 2, 1, 2))
    with pytest.raises(ValueError, match=r"at least one slot, episode and UAV .* got noiseless \[0, 2, 1, 2\]"):
        rollout_stats(empty, empty, empty, 2)
    with pytest.raises(ValueError, match="threads=True must be an integer >= 1 .a bool is not a thread count"):
        runtime.configure(True)


# --- the validation rules: one set, refused by name in the parameter file and in the objects built directly -------
def _bad_values(tp) -> list:
    """Values no rule of this annotation admits: the wrong type always, and for numbers a non-finite one."""
    wrong_type = {int: ["3", 2.5, True], float: ["x", float("nan"), float("inf"), None], bool: [1, "yes"],
                  str: [1, None], int | None: ["3", 1.5, True], list[str]: ["stage1", [1]],
                  str | list[tuple[int, int]]: [5, [[1, "2"]]]}
    return wrong_type[tp]


PLANNING_ENV_KEYS = ("n_uavs", "static_spacing", "max_move", "uav_footprint", "static_footprint", "history", "reward_offset")


@pytest.mark.parametrize("section", ["planner_training", "planning"])
def test_every_key_refuses_a_generated_bad_value_by_name_in_the_file_and_the_object(params, section):
    """For every key of the section, each generated bad value is refused by validate (the parameter file) naming
    'section.key'; a planner_training key also by MADDPGConfig built directly, and a planning key the environment
    takes also by CartographyVecEnv built directly: both call params.check_values, the one copy of the rules."""
    from laeutils.core.params import SCHEMA, SECTIONS, hints, validate
    from laeutils.planning.maddpg import MADDPGConfig
    from tests.configs import planner_config

    checked = 0
    for key in SCHEMA[section]:
        for bad in _bad_values(hints(SECTIONS[section])[key]):
            p = json.loads(json.dumps(params))
            p[section][key] = bad
            with pytest.raises(ParamError, match=f"'{section}.{key}' = "):
                validate(p)
            if section == "planner_training" and key in MADDPGConfig.__dataclass_fields__:
                with pytest.raises(ParamError, match=f"'{section}.{key}' = "):
                    planner_config(**{key: bad})
            if section == "planning" and key in PLANNING_ENV_KEYS and not (key == "static_spacing" and bad is None):
                with pytest.raises(ParamError, match=f"'{section}.{key}' = "):
                    _env(_maps(), **{key: bad})
            checked += 1
    assert checked >= 2 * len(SCHEMA[section])

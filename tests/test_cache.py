"""The planning stages' result cache (laeutils.planning.cache): a result is reused only for the same spec, its maps
matched within a float tolerance, its code by the closure it runs; shipped results only as committed."""
import json
import shutil

import numpy as np
import pytest

from laeutils.core import shipped
from laeutils.planning import cache as C
from laeutils.planning.cache import Cache


def test_the_cache_reuses_a_result_only_for_the_same_spec(tmp_path):
    other = Cache(tmp_path / "other")
    other.get({"what": "floor", "reward": "tps", "x": 9}, lambda: {"v": 9.0})
    cache = Cache(tmp_path / "own", also=[tmp_path / "other"])
    calls = []

    def compute(v):
        return lambda: calls.append(v) or {"v": v}

    assert cache.get({"what": "random", "reward": "tps", "x": 1}, compute(1.0)) == {"v": 1.0}
    assert cache.get({"what": "random", "reward": "tps", "x": 1}, compute(2.0)) == {"v": 1.0}  # reused
    assert cache.get({"what": "random", "reward": "tps", "x": 2}, compute(3.0)) == {"v": 3.0}  # another spec
    assert cache.get({"what": "floor", "reward": "tps", "x": 9}, compute(4.0)) == {"v": 9.0}  # read from `also`
    assert calls == [1.0, 3.0] and (cache.hits, cache.misses) == (2, 2)
    assert len(list((tmp_path / "own").glob("*.json"))) == 2 and len(list((tmp_path / "other").glob("*.json"))) == 1


def test_the_cache_keeps_compute_times_and_finish_counts_them_from_scratch(tmp_path, params, monkeypatch):
    import json
    import time

    from laeutils.pipeline import runtime

    cache = Cache(tmp_path / "c")
    cache.get({"what": "random", "reward": "tps", "x": 1}, lambda: time.sleep(0.2) or {"v": 1})
    assert cache.computed_s >= 0.2 and cache.reused_s == 0
    (stored,) = (tmp_path / "c").glob("*.json")
    assert json.loads(stored.read_text())["compute_s"] >= 0.2
    old = tmp_path / "c" / "greedy-tps-untimed.json"  # a file from before compute times were kept
    spec = {"what": "greedy", "reward": "tps", "x": 2}
    old.write_text(json.dumps({"spec": spec, "result": {"v": 2}}))
    monkeypatch.setattr(Cache, "key", staticmethod(lambda s: "untimed" if s == spec else "k" * 20))
    again = Cache(tmp_path / "c")
    assert again.get(spec, lambda: pytest.fail("recomputed")) == {"v": 2}
    assert (again.hits, again.reused_untimed, again.reused_s) == (1, 1, 0.0)
    assert "written before times were kept" in again.report()
    # a stage that reused 100 s of results: from scratch = wall + 100 s
    reused = type("C", (), {"reused_s": 100.0, "reused_untimed": 0})()
    out = runtime.Stage(params, tmp_path, tmp_path).finish("xx", cache=reused)
    assert out["from_scratch_s"] == pytest.approx(out["wall_s"] + 100.0, abs=0.11)
    assert out["cache_reused_s"] == 100.0 and out["cache_reused_untimed"] == 0


def test_the_cache_key_follows_the_import_closure(tmp_path):
    """deps.source_digest, which the cache's code keys build on: editing any file of a module's import closure
    (here laeutils.planning.ablations') changes it; editing a file outside that closure does not (issue: a
    hand-kept list went stale)."""
    import shutil

    from laeutils.core import deps
    from laeutils.core.paths import project_root

    root = tmp_path / "copy"
    shutil.copytree(project_root() / "laeutils", root / "laeutils", ignore=shutil.ignore_patterns("__pycache__"))
    modules = ("laeutils.planning.ablations",)
    inside = deps.closure([f"import {m}" for m in modules], root)
    outside = sorted(str(p.relative_to(root)) for p in (root / "laeutils").rglob("*.py")
                     if str(p.relative_to(root)) not in inside)
    assert "laeutils/reconstruction/api.py" in inside and "laeutils/world/channel.py" in inside
    assert outside, "every laeutils file is in the closure: the test needs one outside it"
    before = deps.source_digest(modules, root)
    for rel_path in inside:
        f = root / rel_path
        text = f.read_text()
        f.write_text(text + "\n_EDITED = 1\n")
        assert deps.source_digest(modules, root) != before, f"editing {rel_path} left the cache key unchanged"
        f.write_text(text)
    for rel_path in outside:
        (root / rel_path).write_text((root / rel_path).read_text() + "\n_EDITED = 1\n")
    assert deps.source_digest(modules, root) == before


def test_moving_a_module_keeps_the_code_digest(tmp_path):
    """Issue 42 item 1: a module moved to another subpackage, its importers following, computes what it did, so
    the digest (and the shipped results keyed on it) stays; its code changed does not."""
    import re
    import shutil

    from laeutils.core import deps
    from laeutils.core.paths import project_root

    root = tmp_path / "copy"
    shutil.copytree(project_root() / "laeutils", root / "laeutils", ignore=shutil.ignore_patterns("__pycache__"))
    modules = ("laeutils.planning.ablations",)
    before = deps.source_digest(modules, root)
    assert "laeutils/reconstruction/masks.py" in deps.closure([f"import {m}" for m in modules], root)
    shutil.move(root / "laeutils/reconstruction/masks.py", root / "laeutils/world/masks.py")
    for f in (root / "laeutils").rglob("*.py"):
        f.write_text(re.sub(r"\blaeutils\.reconstruction\.masks\b", "laeutils.world.masks", f.read_text()))
    assert "laeutils/world/masks.py" in deps.closure([f"import {m}" for m in modules], root)
    assert deps.source_digest(modules, root) == before
    moved = root / "laeutils/world/masks.py"
    moved.write_text(moved.read_text() + "\n_EDITED = 1\n")
    assert deps.source_digest(modules, root) != before


def test_the_code_digest_ignores_docstrings_comments_and_layout_not_code():
    """Issue 42 item 1: documenting or reflowing code keeps the shipped results; changing what it computes does not."""
    from laeutils.core.deps import code_of

    base = 'def f(x):\n    return x + 1\n'
    same = ('"""A module."""\n# a comment\n\n\ndef f(x):  # why\n    """Add one."""\n'
            '    return (x +\n            1)\n')
    assert code_of(same) == code_of(base)
    for other in ('def f(x):\n    return x + 2\n', 'def f(y):\n    return y + 1\n', 'def f(x):\n    return 1 + x\n'):
        assert code_of(other) != code_of(base), other
    later = 'def f(x):\n    y = 0\n    return x + 1\n'  # a string that is not first in its body is no docstring
    assert code_of('def f(x):\n    y = 0\n    "kept"\n    return x + 1\n') != code_of(later)
    assert code_of('class A:\n    """doc"""\n') == code_of('class A:\n    pass\n')


def _maps(seed=0, e=2, n_t=3):
    return (-80 + 5 * np.random.default_rng(seed).standard_normal((e, n_t, 2, 8, 8))).astype(np.float32)


def test_maps_match_by_their_statistics_within_the_tolerance_not_by_their_bytes():
    maps = _maps()
    fp = C.maps_fingerprint(maps)
    assert fp["shape"] == [2, 3, 2, 8, 8] and len(fp["slot_mean_dbm"]) == 2 and len(fp["slot_mean_dbm"][0]) == 3
    assert fp["slot_mean_dbm"][1][2] == pytest.approx(float(maps[1, 2].astype(np.float64).mean()), rel=1e-12)
    assert fp["episode_std_db"][0] == pytest.approx(float(maps[0].astype(np.float64).std()), rel=1e-12)
    nudged = maps * np.float32(1 + 2e-7)  # the last float32 digits, as another CPU's dataset differs
    assert shipped.same(C.maps_fingerprint(nudged), fp) and nudged.tobytes() != maps.tobytes()
    other = maps.copy()
    other[0, 0, 0, 0, 0] += 1.0  # one cell 1 dB off: a mean moves by 1 / 128 dB
    assert not shipped.same(C.maps_fingerprint(other), fp)
    assert not shipped.same(C.maps_fingerprint(_maps(seed=1)), fp)


def _spec(maps, x=1):
    return {"what": "oracle", "reward": "tps", "x": x, "maps": C.maps_fingerprint(maps)}


def test_a_result_is_found_again_for_maps_that_differ_in_their_last_digits_only(tmp_path):
    maps = _maps()
    cache = Cache(tmp_path)
    cache.get(_spec(maps), lambda: {"v": 1.0})
    again = Cache(tmp_path)
    assert again.get(_spec(maps * np.float32(1 + 2e-7)), lambda: pytest.fail("recomputed")) == {"v": 1.0}
    assert again.get(_spec(_maps(seed=1)), lambda: {"v": 2.0}) == {"v": 2.0}  # other maps, same shape: computed
    assert (again.hits, again.misses) == (1, 1)


def _ship(tmp_path, files: dict):
    """A project root whose checkpoints/ holds `files` {sub: path} and a manifest of their sha256."""
    root = tmp_path / "root"
    manifest = {}
    for sub, src in files.items():
        dst = root / shipped.FOLDER / sub
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src, dst)
        manifest[sub] = {"sha256": shipped.sha256_file(dst), "bytes": dst.stat().st_size}
    (root / shipped.FOLDER / shipped.MANIFEST).write_text(json.dumps({"files": manifest}))
    return root


def test_a_shipped_result_is_read_only_as_committed_and_copied_into_the_stage_cache(tmp_path):
    maps = _maps()
    made = Cache(tmp_path / "made")
    made.get(_spec(maps), lambda: {"v": 7.0})
    (f,) = (tmp_path / "made").glob("*.json")
    root = _ship(tmp_path, {f"planning/{f.name}": f})
    ship = root / shipped.FOLDER / "planning"
    fresh = Cache(tmp_path / "data" / "planning", shipped_folders=[ship])
    assert fresh.get(_spec(maps), lambda: pytest.fail("recomputed")) == {"v": 7.0}
    assert fresh.shipped_hits == 1 and "shipped" not in fresh.report()  # run history, not a result: in the timings
    assert (tmp_path / "data" / "planning" / f.name).is_file(), "a freeze of data/ keeps what was read from shipped"
    stored = json.loads((ship / f.name).read_text())
    stored["result"]["v"] = 8.0  # edited after the manifest was written: not the committed file
    (ship / f.name).write_text(json.dumps(stored))
    edited = Cache(tmp_path / "data2", shipped_folders=[ship])
    assert edited.get(_spec(maps), lambda: {"v": 7.5}) == {"v": 7.5} and edited.shipped_hits == 0


def test_cache_for_reads_the_shipped_results_unless_they_are_switched_off(tmp_path, monkeypatch):
    monkeypatch.setenv(shipped.SWITCH, "1")
    on = C.cache_for(tmp_path, "planning_settings", also=("planning",))
    assert [p.parts[-2:] for p in on.shipped] == [(shipped.FOLDER, "planning_settings"), (shipped.FOLDER, "planning")]
    monkeypatch.setenv(shipped.SWITCH, "0")
    assert C.cache_for(tmp_path, "planning_settings").shipped == []


def test_a_yardsticks_code_digest_ignores_the_trainer_and_a_policys_does_not(tmp_path):
    """Editing maddpg.py (the learned planners) leaves the heuristics' and yardsticks' results cached; editing the
    environment or the stage module recomputes them; a saved policy's result follows the trainer too."""
    from laeutils.core.paths import project_root

    root = tmp_path / "copy"
    shutil.copytree(project_root() / "laeutils", root / "laeutils", ignore=shutil.ignore_patterns("__pycache__"))
    stage = "laeutils.planning.ablations"
    before = {w: C.source_digest.__wrapped__(w, stage, root) for w in ("oracle", "policy")}

    def edited(rel_path):
        f = root / rel_path
        text = f.read_text()
        f.write_text(text + "\n_EDITED = 1\n")
        out = {w: C.source_digest.__wrapped__(w, stage, root) for w in ("oracle", "policy")}
        f.write_text(text)
        return out

    trainer = edited("laeutils/planning/maddpg.py")
    assert trainer["oracle"] == before["oracle"] and trainer["policy"] != before["policy"]
    from laeutils.core import deps

    inside = deps.closure([f"import {m}" for m in C.YARDSTICK_CODE], root)
    assert set(C.NOT_COMPUTING) <= set(inside), "a name in NOT_COMPUTING is no file of the closure (stale list)"
    for rel_path in C.NOT_COMPUTING:  # a new parameter's rule, a progress bar: no result changes
        assert edited(rel_path) == before, f"editing {rel_path} changed a key"
    for rel_path in ("laeutils/planning/env.py", "laeutils/planning/yardsticks.py", "laeutils/planning/ablations.py",
                     "laeutils/reconstruction/recmae.py"):
        assert edited(rel_path)["oracle"] != before["oracle"], f"editing {rel_path} left a yardstick's key unchanged"


# the module whose function computes each shipped folder's results (the second part of their code digest)
STAGE_MODULES = {"planning": "laeutils.planning.evaluation", "planners": "laeutils.planning.evaluation",
                 "planning_settings": "laeutils.planning.ablations", "ablations": "laeutils.planning.ablations"}


def test_every_shipped_cached_result_was_computed_by_the_code_of_this_commit():
    """A shipped yardstick or evaluation whose code digest is not this code's is refused, and the stage computes it
    again (hours, for the oracle and the floor): an edit to a file of the closure, a docstring included, must come
    with a rerun and `python -m laeutils.core.shipped freeze`, or be left out of the digest (cache.NOT_COMPUTING)."""
    from laeutils.core.paths import project_root

    folder = project_root() / shipped.FOLDER
    files = [f for f in sorted(folder.glob("**/*.json")) if f.name != "MANIFEST.json"]
    assert len(files) > 30
    stale = []
    for f in files:
        spec = json.loads(f.read_text())["spec"]
        part = f.relative_to(folder).parts[0]
        if spec["source"] != C.source_digest(spec["what"], STAGE_MODULES[part]):
            stale.append(str(f.relative_to(folder)))
    assert not stale, f"{len(stale)} of {len(files)} shipped results were computed by other code, e.g. {stale[:3]}"

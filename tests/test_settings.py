"""laeutils.core.settings: one source per setting. The annotations are the type checks, the field metadata the rules
and docs/parameters.md, and no config dataclass carries a default that could drift from the profiles."""
import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import laeutils
from laeutils.core import params as P
from laeutils.core import settings as S


@pytest.mark.parametrize("value, tp, ok", [
    (3, int, True), (True, int, False), (3.0, int, False),               # a bool is not an integer, nor is 3.0
    (3, float, True), (float("nan"), float, False), (float("inf"), float, False), (False, float, False),
    (None, int | None, True), ("3", int | None, False),
    ([1, None, 4], list[int | None], True), ([1, 2.5], list[int], False), ([], list[str], True),
    ([1, 2], tuple[int, int], True), ([1, 2, 3], tuple[int, int], False), ([1.0, 2], tuple[float, float], True),
    ("corners", str | list[tuple[int, int]], True), ([[0, 1], [2, 3]], str | list[tuple[int, int]], True),
    ([[0, 1, 2]], str | list[tuple[int, int]], False),
])
def test_conforms_reads_the_annotation(value, tp, ok):
    assert S.conforms(value, tp) is ok


@pytest.mark.parametrize("tp, words", [
    (int, "an integer"), (int | None, "an integer or null"), (tuple[float, float], "a list of two numbers"),
    (list[int | None], "a list of integers or nulls"), (list[str], "a list of strings"),
])
def test_type_words(tp, words):
    assert S.type_words(tp) == words


def test_the_sections_are_the_profiles_sections():
    cpu = P.resolve_profile("cpu")
    assert set(S.SECTIONS) == set(cpu) - {"profile", "planner_runs"}
    for name, cls in S.SECTIONS.items():
        assert {f.name for f in dataclasses.fields(cls)} == set(cpu[name]), name
        cls(**cpu[name])  # each profile's section builds (validate does the same for every profile)


def test_a_section_built_directly_refuses_a_bad_value_by_name():
    good = P.resolve_profile("smoke")["recmae"]
    with pytest.raises(S.ParamError, match=r"'recmae.epochs' = 0 is not allowed: expected an integer >= 1"):
        S.Recmae(**{**good, "epochs": 0})
    with pytest.raises(S.ParamError, match=r"'recmae.warmup_epochs' = 2 .*fewer than recmae.epochs = 2"):
        S.Recmae(**{**good, "warmup_epochs": 2})
    with pytest.raises(S.ParamError, match=r"'training.lr' = -1 "):
        S.Training.of({**good, "lr": -1})  # TrainConfig
    with pytest.raises(TypeError, match="epochs"):
        S.Training.of({k: v for k, v in good.items() if k != "epochs"})  # no default fills a missing key


def test_no_field_has_a_default_but_the_optional_run_key():
    """A default is a second copy of a profile value (it drifted before: tests/test_defaults.py kept them in step)."""
    defaults = {(cls.__name__, f.name) for cls in S.DOCUMENTED for f in dataclasses.fields(cls)
                if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING}
    assert defaults == {("PlannerRun", "episodes")}
    assert P.RUN_OPTIONAL == ("episodes",)


def test_no_config_dataclass_in_the_package_has_a_default():
    found = {}
    for info in pkgutil.walk_packages(laeutils.__path__, "laeutils."):
        for _, cls in inspect.getmembers(importlib.import_module(info.name), inspect.isclass):
            if dataclasses.is_dataclass(cls) and cls.__name__.endswith("Config"):
                found[cls.__name__] = [f.name for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING]
    assert "MADDPGConfig" in found  # TrainConfig is settings.Training: the test above
    assert all(not names for names in found.values()), found


def test_maddpg_config_extends_the_planner_training_keys_by_the_variant_and_seed():
    from laeutils.planning.maddpg import MADDPGConfig

    keys = {f.name for f in dataclasses.fields(MADDPGConfig)}
    assert keys == set(P.SCHEMA["planner_training"]) - {"checkpoint_every"} | {"encoder", "actor_head", "seed"}


def test_the_committed_parameter_docs_are_generated_from_the_fields():
    path = P.project_root() / P.DOC
    assert P.docs_text(path.read_text()) == path.read_text(), "run `python -m laeutils.core.params docs`"


def test_the_docs_show_each_profiles_value():
    text = P.docs_tables()
    assert "| `embed_dim` | – | 768 / 64 / 32 |" in text            # recmae: paper / cpu / smoke
    assert "| `lr` | – | 1.5e-4 / 1e-3 / 1e-3 |" in text            # short floats
    assert "| `area_m` | m | 256 |" in text                         # one value when the profiles agree

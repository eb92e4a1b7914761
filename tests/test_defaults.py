"""Constructors that model the paper take their values from the parameters: a default that differs from
the profile would be a silent wrong result for the next caller. Every laeutils class with `from_params` has, for
each constructor argument named like a parameter, no default or the `cpu` profile's value. (The config dataclasses
have no defaults at all: tests/test_settings.py.)"""
import importlib
import inspect
import pkgutil

import pytest

import laeutils
from laeutils.core import params as P

CPU = P.resolve_profile("cpu")
# constructor argument -> parameter key, where the names differ
ALIASES = {"speed_mps": "mobility.speed_mps", "road_width_m": "mobility.road_width_m", "sigma_db": "channel.sigma_nlos_db",
           "cell_m": "grid.cell_m", "area_m": "grid.area_m", "frames": "dataset.frames_per_slot",
           "dim": "recmae.embed_dim", "patch": "recmae.patch_size", "width": "ae.width", "latent": "ae.latent"}
# arguments that are not the paper's quantities (implementation knobs), allowed to have defaults
KNOBS = {"workers", "max_pad_factor", "batch_size", "seed", "keep_observed", "in_chans", "smoothing", "power",
         "max_range_m", "lane"}


def _classes_with_from_params():
    out = []
    for info in pkgutil.walk_packages(laeutils.__path__, "laeutils."):
        mod = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(mod, inspect.isclass):
            if cls.__module__ == mod.__name__ and hasattr(cls, "from_params"):
                out.append(cls)
    return out


def _profile_value(name):
    key = ALIASES.get(name)
    if key:
        sec, k = key.split(".")
        return True, CPU[sec][k]
    hits = [sec[name] for sec in CPU.values() if isinstance(sec, dict) and name in sec]
    return (True, hits[0]) if hits and all(h == hits[0] for h in hits) else (False, None)


CLASSES = _classes_with_from_params()


def test_the_scan_finds_the_paper_models():
    names = {c.__name__ for c in CLASSES}
    assert {"ChannelModel", "Crossroad", "RecMAE", "CompletionAE", "CartographyVecEnv", "PerSlotReconstructor",
            "KrigingReconstructor", "TPSReconstructor"} <= names


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_defaults_are_absent_or_equal_to_the_cpu_profile(cls):
    for name, p in inspect.signature(cls.__init__).parameters.items():
        if name == "self" or p.default is inspect.Parameter.empty or name in KNOBS:
            continue
        known, value = _profile_value(name)
        assert known, f"{cls.__name__}({name}={p.default!r}): a default for a modelled quantity with no parameter"
        assert p.default == value or (isinstance(value, list) and tuple(value) == p.default), \
            f"{cls.__name__}({name}={p.default!r}) differs from the cpu profile's {value!r}"


def test_from_params_uses_the_profile(params):
    from laeutils.world.channel import ChannelModel
    from laeutils.world.mobility import Crossroad

    params["mobility"]["turn_prob"] = 0.77
    params["channel"]["n_nlos"] = 3.1
    assert Crossroad.from_params(params).turn_prob == 0.77
    assert ChannelModel.from_params(params).n_nlos == 3.1

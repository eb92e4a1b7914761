"""The machinery of the parameter sections: a field's `setting(...)` metadata (rule, allowed words, unit, source,
meaning), the rules, the type check read from the annotation (`conforms`), and `Section`, which checks a section
when it is built."""
import math
from dataclasses import MISSING, dataclass, field, fields
from functools import cache
from types import NoneType, UnionType
from typing import Any, Callable, ClassVar, Union, get_args, get_origin, get_type_hints

FORMATION_NAMES = ("quadrants", "centre", "corners")  # laeutils.planning.env.FORMATIONS (kept import-free here)
PLANNERS = ("madp", "cnn_attention", "cnn")          # laeutils.planning.runs.PLANNERS
DEVICES = ("auto", "cpu", "cuda")                    # laeutils.core.device.DEVICES
PRECISIONS = ("fp32", "bf16")                        # laeutils.core.device.PRECISIONS
REWARD_RECONSTRUCTORS = ("stage1", "tuned", "tps", "kriging")  # laeutils.planning.rewards (the one list)
ABLATION_YARDSTICKS = ("random", "greedy", "static", "oracle", "floor")  # laeutils.planning.ablations.SLUGS


class ParamError(ValueError):
    """A parameter is unknown, of the wrong type, or out of range."""


def fail(key: str, value: Any, allowed: str) -> None:
    """Raise the one message shape: parameter 'section.key' = value is not allowed: expected …"""
    raise ParamError(f"parameter '{key}' = {value!r} is not allowed: expected {allowed}")


# --- rules: a value of the field's type -> allowed? ------------------------------------------------------------------
def positive(v) -> bool:
    return v > 0


def nonneg(v) -> bool:
    return v >= 0


def ratio(v) -> bool:
    """In (0, 1]."""
    return 0 < v <= 1


def share(v) -> bool:
    """In [0, 1)."""
    return 0 <= v < 1


def probability(v) -> bool:
    return 0 <= v <= 1


def odd(v) -> bool:
    return v >= 1 and v % 2 == 1


def even(v) -> bool:
    return v >= 2 and v % 2 == 0


def at_least(n) -> Callable:
    return lambda v: v >= n


def one_of(names) -> Callable:
    return lambda v: v in names


def optional(rule) -> Callable:
    """null, or a value `rule` allows."""
    return lambda v: v is None or rule(v)


def each(rule, at_least_n: int = 1, length: int | None = None) -> Callable:
    """A list of at least `at_least_n` (or exactly `length`) values, each allowed by `rule`."""
    return lambda v: (len(v) == length if length is not None else len(v) >= at_least_n) and all(rule(x) for x in v)


def ordered(rule) -> Callable:
    """[low, high] with low <= high and `rule` allowing low."""
    return lambda v: v[0] <= v[1] and rule(v[0])


def distinct_holding(names, required: str) -> Callable:
    """A list of `names` without repeats that holds `required`."""
    return lambda v: required in v and len(set(v)) == len(v) and all(x in names for x in v)


def formation(v) -> bool:
    """A formation name, or any list of [row, col] cells (their count and range: laeutils.core.params)."""
    return not isinstance(v, str) or v in FORMATION_NAMES


def setting(rule: Callable | None, allowed: str, unit: str, source: str, doc: str, default=MISSING):
    """A section field: `rule` (None: any value of the type), the words for what is allowed (in the error
    message), its unit ('–' for none), its source ('paper', 'ours', …) and its meaning (docs/parameters.md)."""
    return field(default=default, metadata={"rule": rule, "allowed": allowed, "unit": unit, "source": source, "doc": doc})


# --- types: the field's annotation is the check ---------------------------------------------------------------------
def conforms(value, tp) -> bool:
    """Is `value` (as YAML gives it) of type `tp`: int (not bool), float (finite; an int is fine), bool, str, None,
    list[X], tuple[X, Y] (a list of that length) and unions of them."""
    origin, args = get_origin(tp), get_args(tp)
    if origin in (Union, UnionType):
        return any(conforms(value, a) for a in args)
    if origin is list:
        return isinstance(value, list) and all(conforms(x, args[0]) for x in value)
    if origin is tuple:
        return isinstance(value, (list, tuple)) and len(value) == len(args) and all(map(conforms, value, args))
    if tp is NoneType:
        return value is None
    if tp is bool or tp is str:
        return isinstance(value, tp)
    if isinstance(value, bool):
        return False
    if tp is int:
        return isinstance(value, int)
    if tp is float:
        return isinstance(value, (int, float)) and math.isfinite(value)
    raise TypeError(f"no check for the annotation {tp!r}")


_SINGULAR = {int: "an integer", float: "a number", bool: "true or false", str: "a string", NoneType: "null"}
_PLURAL = {int: "integers", float: "numbers", bool: "booleans", str: "strings", NoneType: "nulls"}
_COUNT = {2: "two", 3: "three"}


def type_words(tp, plural: bool = False) -> str:
    """`tp` in words: 'an integer or null', 'a list of two numbers', 'a list of integers or nulls'."""
    origin, args = get_origin(tp), get_args(tp)
    if origin in (Union, UnionType):
        return " or ".join(type_words(a, plural) for a in args)
    if origin is list:
        return ("lists" if plural else "a list") + " of " + type_words(args[0], plural=True)
    if origin is tuple:
        return ("lists" if plural else "a list") + f" of {_COUNT.get(len(args), len(args))} " + type_words(args[0], True)
    return (_PLURAL if plural else _SINGULAR)[tp]


@cache
def hints(cls) -> dict:
    """The resolved annotations of a section's fields."""
    return get_type_hints(cls)


@dataclass(frozen=True, kw_only=True)
class Section:
    """A section of the parameters: built from its keys (keyword-only), checked on construction."""

    name: ClassVar[str] = ""
    """the section's key in params.yaml (and in the error messages)"""
    title: ClassVar[str] = ""
    """what docs/parameters.md adds to the section's heading"""
    notes: ClassVar[dict] = {}
    """key -> (unit, source, meaning) where this section documents an inherited key in its own words"""

    def __post_init__(self):
        types = hints(type(self))
        for f in fields(self):
            check(f"{self.name}.{f.name}", getattr(self, f.name), types[f.name], f.metadata)
        self.rules()

    def rules(self) -> None:
        """The rules between keys of this section (raise ParamError); rules across sections: laeutils.core.params."""

    @classmethod
    def of(cls, values: dict, **extra):
        """The section from a params.yaml mapping (only this class's keys taken), `extra` keys added or replaced."""
        names = {f.name for f in fields(cls)}
        return cls(**{**{k: v for k, v in values.items() if k in names}, **extra})


def check(key: str, value, tp, meta) -> None:
    """`value` of the field at 'section.key': its type (from the annotation), then its rule."""
    if not conforms(value, tp):
        fail(key, value, f"{type_words(tp)}, {meta['allowed']}")
    if meta.get("rule") is not None and not meta["rule"](value):
        fail(key, value, meta["allowed"])


section = dataclass(frozen=True, kw_only=True)

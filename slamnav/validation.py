"""Validated configuration dataclasses: one error type, one message, one ``--set`` parser.

Every config dataclass of slamnav (``NavConfig``, ``TrainConfig``'s sections, ``DDPGConfig``,
``RBPFOptions``, ``RealityGap``, …) is a frozen dataclass whose ``__post_init__`` calls
:func:`check`. The field's *type annotation* says what kind of value it takes; the keyword
*rules* add the range. Nothing else is hand-written::

    from dataclasses import dataclass
    from slamnav.validation import check, ge, gt, one_of, each

    @dataclass(frozen=True)
    class LidarConfig:
        beams: int = 10
        fov: float = 3.14
        noise: tuple[float, ...] = (0.01,)
        mode: str = "sector"

        def __post_init__(self):
            check(self, beams=ge(1), fov=gt(0), noise=each(ge(0)), mode=one_of("sector", "nearest"))

    LidarConfig(beams=0)
    # ConfigError: LidarConfig field 'beams' must be an integer ≥ 1, got 0

The one message format is ``{owner} field '{path}' {why}, got {value!r}``: ``owner`` is the
class name (``NavConfig``) or ``config`` for a training config, ``path`` the field's dotted path
(``env.max_steps``, ``agent.param_noise.target``) when the dataclass was built inside another.

Types, read from the annotations (``from __future__ import annotations`` is fine):

* ``bool`` takes only ``True``/``False``; ``int`` an integer that is not a bool; ``float`` any
  real number that is not a bool and not NaN (stored as ``float``) — so ``--set lr=true`` fails;
* ``str``; ``dict`` (a TOML table); ``X | None`` (``None`` also allowed; rules skip ``None``);
* ``tuple[int, ...]`` a list or tuple of integers, ``tuple[float, float]`` exactly two numbers,
  bare ``tuple`` any list (stored as a tuple): a scalar where a list belongs names the field;
* a dataclass type: an instance, or a dict converted with :func:`build` (errors get the dotted
  path);
* any other class: ``isinstance``; ``Callable``/``Any``/unresolvable annotations: not checked.

Rules (each a :class:`Rule`: a test and the words of the message): :func:`gt`, :func:`ge`,
:func:`lt`, :func:`le`, :func:`between` (``between(0, 1, hi_open=True)`` is [0, 1)),
:func:`finite`, :func:`one_of`, :func:`each` (applies a rule to every element), :func:`size`
(a list's length), :func:`all_of` (several rules). Checks between fields go after
:func:`check` with :func:`require` (``require(self, self.lo < self.hi, "hi", "must be > lo")``).

Other entry points:

* :class:`ConfigError` — the one error type (a ``ValueError``); ``ConfigError.bad(...)`` makes
  the formatted message; the CLI prints it on one line and exits with status 2.
* :func:`build` ``(cls, data, owner=None)`` — a dataclass from a dict (a TOML table): unknown
  keys are named with the known ones, nested tables become nested dataclasses.
* :func:`replace` ``(obj, **changes)`` — ``dataclasses.replace`` that names unknown fields.
* :func:`apply_set` ``(data, items, cls, aliases={})`` — ``--set KEY=VALUE`` strings applied to a
  config dict. VALUE is TOML (``3``, ``1e-4``, ``true``, ``[64, 64]``); a word that is not TOML
  is a string; for a field annotated ``str`` the text is always the string (``pose_source=true``
  is the word "true"); ``none`` is ``None`` where the field allows ``None``. Validation happens
  when the dict is built, so an unknown key is named by :func:`build`.
* :func:`field_names` ``(cls)`` — a dataclass's field names.
* :func:`choose` ``(table, name, what)`` — a named entry (a profile) of a table, or a
  ConfigError listing the names.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import numbers
import sys
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path

__all__ = ["ConfigError", "Rule", "check", "require", "build", "replace", "apply_set", "parse_value",
           "split_set", "field_type", "field_names", "choose", "gt", "ge", "lt", "le", "between", "finite",
           "one_of", "each", "size", "all_of"]

_MISSING = object()


class ConfigError(ValueError):
    """A configuration value is wrong. ``field`` (dotted path), ``why``, ``value`` and ``owner``
    are kept when the error is about a field, so an enclosing config can re-address it."""

    def __init__(self, message: str):
        super().__init__(message)
        self.field = self.why = self.owner = None
        self.value = _MISSING

    @classmethod
    def bad(cls, field: str, why: str, value=_MISSING, owner: str = "config") -> "ConfigError":
        got = "" if value is _MISSING else f", got {value!r}"
        err = cls(f"{owner} field '{field}' {why}{got}")
        err.field, err.why, err.value, err.owner = field, why, value, owner
        return err

    def under(self, prefix: str, owner: str) -> "ConfigError":
        """The same error seen from the enclosing config: field ``prefix.field``, its owner."""
        if self.field is None:
            return ConfigError(f"{owner} field '{prefix}': {self}")
        return ConfigError.bad(f"{prefix}.{self.field}", self.why, self.value, owner)


def read_toml(path, error=None, what: str = "file") -> dict:
    """Read the TOML file ``path``; a missing file or broken TOML raises ``error`` (default
    :class:`ConfigError`) with one line naming the file: the one place configs and layouts
    are read from disk."""
    error = error or ConfigError
    try:
        return tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise error(f"{what} {path} not found") from None
    except tomllib.TOMLDecodeError as e:
        raise error(f"{what} {path} is not valid TOML: {e}") from None


def owner_of(cls) -> str:
    """The word for ``cls`` in messages: its ``config_name`` attribute, else its class name."""
    return getattr(cls, "config_name", cls.__name__)


# -- rules -------------------------------------------------------------------------------------

class Rule:
    """A test on a (type-checked) value and the words that follow "must be <type>" in the message.
    ``replaces_type``: the words say everything (``one of 'a', 'b'``), the type is not named."""

    def __init__(self, test, text: str, replaces_type: bool = False):
        self.test, self.text, self.replaces_type = test, text, replaces_type

    def __call__(self, value) -> bool:
        try:
            return bool(self.test(value))
        except TypeError:
            return False


def gt(lo) -> Rule:
    return Rule(lambda v: v > lo, f"> {lo}")


def ge(lo) -> Rule:
    return Rule(lambda v: v >= lo, f"≥ {lo}")


def lt(hi) -> Rule:
    return Rule(lambda v: v < hi, f"< {hi}")


def le(hi) -> Rule:
    return Rule(lambda v: v <= hi, f"≤ {hi}")


def between(lo, hi, lo_open: bool = False, hi_open: bool = False) -> Rule:
    """``lo ≤ v ≤ hi``; ``lo_open``/``hi_open`` make that end strict."""
    def test(v):
        return (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    return Rule(test, f"in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}")


def finite() -> Rule:
    return Rule(lambda v: math.isfinite(v), "and finite")


def one_of(*choices) -> Rule:
    return Rule(lambda v: v in choices, "one of " + ", ".join(repr(c) for c in choices), True)


def each(rule: Rule) -> Rule:
    """``rule`` for every element of a list."""
    return Rule(lambda v: all(rule(x) for x in v), f"each {rule.text}")


def size(n: int | None = None, lo: int | None = None) -> Rule:
    """A list of exactly ``n`` elements, or of at least ``lo``."""
    if n is not None:
        return Rule(lambda v: len(v) == n, f"of length {n}")
    return Rule(lambda v: len(v) >= lo, f"of length ≥ {lo}")


def all_of(*rules: Rule) -> Rule:
    return Rule(lambda v: all(r(v) for r in rules), " and ".join(r.text for r in rules),
                any(r.replaces_type for r in rules))


# -- types -------------------------------------------------------------------------------------

class _Mismatch(Exception):
    pass


_HINTS: dict[type, dict] = {}


def _hints(cls) -> dict:
    """The resolved annotations of a dataclass (cached); unresolvable ones read as ``Any``."""
    if cls not in _HINTS:
        try:
            hints = typing.get_type_hints(cls)
        except Exception:                              # a name only imported for type checkers
            hints = {}
            ns = vars(sys.modules.get(cls.__module__, object()))
            for f in dataclasses.fields(cls):
                try:
                    hints[f.name] = eval(f.type, ns) if isinstance(f.type, str) else f.type
                except Exception:
                    hints[f.name] = typing.Any
        _HINTS[cls] = hints
    return _HINTS[cls]


def _describe(tp) -> str:
    """Words for a type: "an integer", "a list of numbers", "a number or none"."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        parts = [_describe(a) for a in args if a is not type(None)]
        return " or ".join(parts) + (" or none" if type(None) in args else "")
    if tp is bool:
        return "true or false"
    if tp is int:
        return "an integer"
    if tp is float:
        return "a number"
    if tp is str:
        return "a string"
    if tp is dict or origin is dict:
        return "a table"
    if tp in (tuple, list) or origin in (tuple, list):
        if not args:
            return "a list"
        if len(args) == 2 and args[1] is Ellipsis:
            return "a list of " + _plural(args[0])
        if all(a == args[0] for a in args):
            return f"a list of {len(args)} " + _plural(args[0])
        return f"a list of {len(args)} values"
    if dataclasses.is_dataclass(tp):
        return f"a table of {tp.__name__} fields"
    if isinstance(tp, type):
        return f"a {tp.__name__}"
    return "a value"


def _plural(tp) -> str:
    return {int: "integers", float: "numbers", str: "strings", bool: "booleans"}.get(
        tp, _describe(tp) + "s")


def _coerce(v, tp):
    """``v`` checked against ``tp`` and converted (list → tuple, int → float, dict → dataclass);
    raises :class:`_Mismatch`, or a :class:`ConfigError` from a nested dataclass."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is typing.Any or tp is object or isinstance(tp, (str, typing.TypeVar)):
        return v
    if origin in (typing.Union, types.UnionType):
        nested = None
        for arm in args:
            try:
                return _coerce(v, arm)
            except _Mismatch:
                pass
            except ConfigError as e:
                nested = e
        if nested is not None:
            raise nested
        raise _Mismatch
    if tp is type(None):
        if v is None:
            return v
        raise _Mismatch
    if tp is bool:
        if isinstance(v, (bool,)) or type(v).__name__ == "bool_":
            return bool(v)
        raise _Mismatch
    if tp is int:
        if isinstance(v, numbers.Integral) and not isinstance(v, bool) and type(v).__name__ != "bool_":
            return int(v)
        raise _Mismatch
    if tp is float:
        if isinstance(v, numbers.Real) and not isinstance(v, bool) and type(v).__name__ != "bool_" \
                and not math.isnan(v):
            return float(v)
        raise _Mismatch
    if tp is dict or origin is dict:
        if isinstance(v, Mapping):
            return v
        raise _Mismatch
    if tp in (tuple, list) or origin in (tuple, list):
        if not isinstance(v, (tuple, list)):
            raise _Mismatch
        if args and len(args) == 2 and args[1] is Ellipsis:
            v = [_coerce(x, args[0]) for x in v]
        elif args:
            if len(v) != len(args):
                raise _Mismatch
            v = [_coerce(x, a) for x, a in zip(v, args)]
        return tuple(v) if (tp is tuple or origin is tuple) else list(v)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(v, tp):
            return v
        if isinstance(v, Mapping):
            return build(tp, v)
        raise _Mismatch
    if isinstance(tp, type):
        if isinstance(v, tp):
            return v
        raise _Mismatch
    return v                                            # Callable[...], Literal, … : not checked


def field_names(cls) -> list[str]:
    """The field names of the dataclass ``cls``."""
    return [f.name for f in dataclasses.fields(cls)]


# -- checking ----------------------------------------------------------------------------------

def check(obj, **rules: Rule) -> None:
    """Validate (and normalise) every field of the dataclass instance ``obj``: its annotated type,
    then ``rules[name]`` when given. Call it first thing in ``__post_init__``."""
    cls, owner = type(obj), owner_of(type(obj))
    names = {f.name for f in dataclasses.fields(cls)}
    stray = set(rules) - names
    if stray:
        raise TypeError(f"check({cls.__name__}): rules for unknown fields {sorted(stray)}")
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        v, tp, rule = getattr(obj, f.name), hints.get(f.name, typing.Any), rules.get(f.name)
        try:
            new = _coerce(v, tp)
        except _Mismatch:
            raise ConfigError.bad(f.name, _why(tp, rule), v, owner) from None
        except ConfigError as e:
            raise e.under(f.name, owner) from None
        if rule is not None and new is not None and not rule(new):
            raise ConfigError.bad(f.name, _why(tp, rule), v, owner)
        if new is not v:
            object.__setattr__(obj, f.name, new)


def _why(tp, rule: Rule | None) -> str:
    if rule is None:
        return f"must be {_describe(tp)}"
    if rule.replaces_type:
        return f"must be {rule.text}"
    sep = ", " if rule.text.startswith("each") else " "
    return f"must be {_describe(tp)}{sep}{rule.text}"


def require(obj, ok: bool, name: str, why: str) -> None:
    """A check between fields: unless ``ok``, raise the error for field ``name`` (``why`` reads
    after the field's name: "must be greater than min_range")."""
    if not ok:
        raise ConfigError.bad(name, why, getattr(obj, name), owner_of(type(obj)))


def build(cls, data, owner: str | None = None):
    """An instance of dataclass ``cls`` from a dict of its fields (unknown keys named)."""
    if isinstance(data, cls):
        return data
    who = owner or owner_of(cls)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{who} must be a table of {cls.__name__} fields, got {data!r}")
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ConfigError.bad(unknown[0], f"is unknown (known: {', '.join(names)})", owner=who)
    hints, kwargs, mismatch = _hints(cls), {}, None
    for k, v in data.items():                          # the types, also for a class without check()
        tp = hints.get(k, typing.Any)
        try:
            kwargs[k] = _coerce(v, tp)
        except _Mismatch:
            kwargs[k] = v
            mismatch = mismatch or ConfigError.bad(k, _why(tp, None), v, who)
        except ConfigError as e:
            raise e.under(k, who) from None
    try:
        obj = cls(**kwargs)
    except ConfigError as e:                            # the class's own check(), with its rules
        if e.field is None:
            raise
        value = data[e.field] if e.field in data else e.value      # as the user wrote it
        raise ConfigError.bad(e.field, e.why, value, who) from None
    except (TypeError, ValueError) as e:                # a dataclass not converted to check()
        raise mismatch or ConfigError(f"{who}: {e}") from None
    if mismatch is not None:
        raise mismatch
    return obj


def replace(obj, **changes):
    """``dataclasses.replace`` that names an unknown field instead of a TypeError."""
    names = [f.name for f in dataclasses.fields(obj) if f.init]
    unknown = sorted(set(changes) - set(names))
    if unknown:
        raise ConfigError.bad(unknown[0], f"is unknown (known: {', '.join(names)})",
                              owner=owner_of(type(obj)))
    return dataclasses.replace(obj, **changes)


def choose(table_: Mapping, name: str, what: str = "profile"):
    """``table_[name]``, or a ConfigError naming ``name`` and the choices."""
    if name not in table_:
        raise ConfigError(f"unknown {what} {name!r}; {what}s: {', '.join(sorted(table_))}")
    return table_[name]


# -- --set KEY=VALUE ---------------------------------------------------------------------------

def parse_value(text: str):
    """A ``--set`` value as TOML (``3``, ``1e-4``, ``true``, ``[256, 256]``, ``"env2"``); a bare
    word that is not TOML is taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def split_set(item: str) -> tuple[str, str]:
    """``"key=value"`` → ``("key", "value")`` (stripped)."""
    if not isinstance(item, str) or "=" not in item:
        raise ConfigError(f"--set expects key=value, got {item!r}")
    key, text = item.split("=", 1)
    if not key.strip():
        raise ConfigError(f"--set expects key=value, got {item!r}")
    return key.strip(), text.strip()


def field_type(cls, dotted: str):
    """The annotated type of a dotted field of ``cls`` (through nested dataclasses), or None when
    there is no such field."""
    parts = dotted.split(".")
    for i, part in enumerate(parts):
        fields = {f.name: f for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else {}
        if part not in fields:
            return None
        tp = _hints(cls).get(part, typing.Any)
        if i == len(parts) - 1:
            return tp
        cls = _dataclass_in(tp)
        if cls is None:
            return None
    return None


def _dataclass_in(tp):
    for t in (tp, *typing.get_args(tp)):
        if dataclasses.is_dataclass(t) and isinstance(t, type):
            return t
    return None


def _allows(tp, kind) -> bool:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return any(_allows(a, kind) for a in typing.get_args(tp))
    return tp is kind


def _value_for(tp, text: str):
    if tp is not None and _allows(tp, type(None)) and text.lower() in ("none", "null"):
        return None
    value = parse_value(text)
    if tp is not None and _allows(tp, str) and not isinstance(value, str):
        other = [a for a in typing.get_args(tp) if a not in (str, type(None))]
        if not any(_fits(value, a) for a in other):
            return text                                 # pose_source=true is the word "true"
    return value


def _fits(value, tp) -> bool:
    try:
        _coerce(value, tp)
        return True
    except (_Mismatch, ConfigError):
        return False


def apply_set(data: dict, items, cls, aliases: Mapping | None = None) -> dict:
    """``--set KEY=VALUE`` strings applied to a copy of the config dict ``data`` of dataclass
    ``cls`` (dotted keys make nested tables; ``aliases`` maps short keys to dotted ones)."""
    data = copy.deepcopy(dict(data))
    for item in items:
        key, text = split_set(item)
        key = (aliases or {}).get(key, key)
        parts, node = key.split("."), data
        for i, p in enumerate(parts[:-1]):
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError.bad(".".join(parts[:i + 1]), "is not a table", node, owner_of(cls))
        node[parts[-1]] = _value_for(field_type(cls, key), text)
    return data

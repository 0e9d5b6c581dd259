"""Sweep configs: a YAML file read, checked and turned into the arguments of :func:`fpulib.scale.sweep.sweep`.

The config is a YAML mapping with the keys of :data:`CONFIG_KEYS`::

    grid:                 # fpulib.scale.grid.GRID_KEYS -> a value or a list of values
      n: [64, 128]
      percent: [0.5, 1.0, 2.0]
      coupling: [symmetric, asymmetric]
    draws: 100
    seed: 0
    span: 1.5             # t_end / T_R (or t_end: absolute)
    method: bm6
    # batch, t_end, sample_every, window, dt, keep_series, series_points: as fpulib.scale.sweep.sweep

Read as a user means it, not as YAML 1.1's letter: the file is UTF-8 (a byte-order mark is
allowed), a number written ``1e-3`` is the number (PyYAML reads it as a string), and a key given
twice is refused (PyYAML keeps the last one in silence).  Non-UTF-8 bytes, NUL bytes and files
over :data:`MAX_CONFIG_BYTES` are refused naming the file and the place.
"""

from __future__ import annotations

import re
import stat
from pathlib import Path

__all__ = ["CONFIG_KEYS", "MAX_CONFIG_BYTES", "REQUIRED_KEYS", "ConfigError", "load_config", "sweep_arguments"]

#: Keys a sweep config may hold (``grid`` and ``draws`` are required).
CONFIG_KEYS = (
    "grid",
    "draws",
    "seed",
    "batch",
    "span",
    "t_end",
    "sample_every",
    "window",
    "method",
    "dt",
    "keep_series",
    "series_points",
)
#: Keys a config must hold.
REQUIRED_KEYS = ("grid", "draws")
#: Largest config file read (bytes).
MAX_CONFIG_BYTES = 1024**2

# YAML 1.2's floats that YAML 1.1 (PyYAML) reads as strings: an exponent without a dot (1e-3, 5E2)
_FLOAT_12 = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class ConfigError(ValueError):
    """A config or a command-line value that cannot run; the message names the key and the allowed values."""


# YAML 1.1 integer and float forms that YAML 1.2 reads otherwise (or not as numbers): a leading zero (octal in
# 1.1: ``010`` is 8), base 60 (``1:30`` is 90), binary, underscores.  Refused, naming the key's value.
_AMBIGUOUS_NUMBER = re.compile(r"^[-+]?(?:0[0-9_]+|0b[01_]+|[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?|.*_.*)$")
#: Largest number of values a config may expand to through YAML aliases (a "billion laughs" is refused).
MAX_CONFIG_VALUES = 10_000


def _loader():
    import yaml

    class Loader(yaml.SafeLoader):
        """SafeLoader that refuses duplicate keys, reads ``1e-3`` as a float, refuses YAML 1.1's ambiguous
        number forms and numbers that underflow to 0 or overflow, and keeps merge keys (``<<``)."""

    def mapping(loader, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # ``<<: *base``: SafeLoader merges it (explicit keys win)
            key = loader.construct_object(key_node, deep=deep)
            try:
                hash(key)
            except TypeError:
                continue  # PyYAML's own error follows
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"key {key!r} is given twice (lines {seen[key] + 1} and {key_node.start_mark.line + 1}); keep one",
                    key_node.start_mark,
                )
            seen[key] = key_node.start_mark.line
        return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)

    def _refuse(node, why):
        raise yaml.constructor.ConstructorError(
            None, None, f"the number {node.value!r} (line {node.start_mark.line + 1}) {why}", node.start_mark
        )

    def integer(loader, node):
        if _AMBIGUOUS_NUMBER.match(node.value):
            _refuse(
                node,
                "is read differently by YAML 1.1 and 1.2 (octal, base 60, binary or with '_'); write it in decimal",
            )
        return yaml.SafeLoader.construct_yaml_int(loader, node)

    def real(loader, node):
        if _AMBIGUOUS_NUMBER.match(node.value):
            _refuse(node, "is read differently by YAML 1.1 and 1.2 (base 60 or with '_'); write it in decimal")
        value = yaml.SafeLoader.construct_yaml_float(loader, node)
        text = node.value.lower().lstrip("+-")
        if value == 0.0 and any(c in "123456789" for c in text.split("e")[0]):
            _refuse(node, "underflows to 0 as a float64; give a value above 1e-300")
        if value in (float("inf"), float("-inf")) and not text.startswith(".inf"):
            _refuse(node, "overflows a float64; give a finite value")
        return value

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    Loader.add_constructor("tag:yaml.org,2002:int", integer)
    Loader.add_constructor("tag:yaml.org,2002:float", real)
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))
    return Loader


def _count_values(obj, budget: int) -> int:
    """The number of values in ``obj`` with every alias expanded, counted up to ``budget`` + 1 (no further)."""
    count, todo = 0, [obj]
    while todo and count <= budget:
        item = todo.pop()
        count += 1
        if isinstance(item, dict):
            todo.extend(item.keys())
            todo.extend(item.values())
        elif isinstance(item, list):
            todo.extend(item)
    return count


def _did_you_mean(key, allowed) -> str:
    """``; did you mean 'draws'? ...`` for a key that looks like an allowed one, naming any non-ASCII letter."""
    import difflib
    import unicodedata

    if not isinstance(key, str):
        return ""
    foreign = [c for c in key if ord(c) > 127]
    plain = unicodedata.normalize("NFKD", key).encode("ascii", "ignore").decode()
    ascii_twin = "".join(_LOOKALIKES.get(c, c) for c in key)
    guess = difflib.get_close_matches(ascii_twin, allowed, n=1) or difflib.get_close_matches(plain, allowed, n=1)
    parts = []
    if guess:
        parts.append(f"did you mean {guess[0]!r}?")
    if foreign:
        names = ", ".join(f"{c!r} ({unicodedata.name(c, f'U+{ord(c):04X}')})" for c in dict.fromkeys(foreign))
        parts.append(f"it holds the non-ASCII character {names}")
    return f"; {'; '.join(parts)}" if parts else ""


# Cyrillic and Greek letters that look like Latin ones (the common look-alikes of a copied config key).
_LOOKALIKES = dict(
    zip("аеорсухіјѕԁԛԝАВЕКМНОРСТХαορτυνΑΒΕΗΙΚΜΝΟΡΤΥΧ", "aeopcyxijsdqwABEKMHOPCTXaoptuvABEHIKMNOPTYX", strict=True)
)


def _text(path: Path) -> str:
    try:
        if path.is_dir():
            raise ConfigError(f"config {path} is a folder; give the YAML file")
        if not stat.S_ISREG(path.stat().st_mode):  # a FIFO or a device would block or never end
            raise ConfigError(f"config {path} is not a regular file (a pipe or a device?); give the YAML file")
        with open(path, "rb") as f:
            raw = f.read(MAX_CONFIG_BYTES + 1)  # bounded as read, whatever stat said
        if len(raw) > MAX_CONFIG_BYTES:
            raise ConfigError(f"config {path} has more than {MAX_CONFIG_BYTES} bytes: is it the right file?")
    except FileNotFoundError:
        raise ConfigError(f"config {path} does not exist; give the path of a YAML sweep config") from None
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc.strerror}") from None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ConfigError(f"config {path} is UTF-16 text; save it as UTF-8")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ConfigError(
            f"config {path} is not UTF-8 text: byte {exc.start} (line {line}) is 0x{raw[exc.start]:02x}; save it as UTF-8"
        ) from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise ConfigError(f"config {path} line {line} holds a NUL byte; save it as plain UTF-8 text")
    return text


def load_config(path) -> dict:
    """Read and check the form of a sweep config (YAML); :class:`ConfigError` names the file and the bad key.

    Checks the encoding, the YAML, the keys (:data:`CONFIG_KEYS`, :data:`REQUIRED_KEYS`, no key
    twice) and that ``grid`` is a mapping; the values are checked by :func:`sweep_arguments`.
    """
    import yaml

    path = Path(path)
    text = _text(path)
    try:
        config = yaml.load(text, Loader=_loader())
    except yaml.YAMLError as exc:
        raise ConfigError(f"config {path} is not valid YAML: {' '.join(str(exc).split())}") from None
    if _count_values(config, MAX_CONFIG_VALUES) > MAX_CONFIG_VALUES:
        raise ConfigError(
            f"config {path} expands to more than {MAX_CONFIG_VALUES} values through its YAML aliases (&name, *name); "
            "write the grid out"
        )
    if not isinstance(config, dict):
        raise ConfigError(f"config {path} must be a mapping with keys {', '.join(CONFIG_KEYS)}")
    unknown = [k for k in config if k not in CONFIG_KEYS]
    if unknown:
        raise ConfigError(
            f"config key {unknown[0]!r} is not allowed; allowed keys: {', '.join(CONFIG_KEYS)}"
            f"{_did_you_mean(unknown[0], CONFIG_KEYS)}"
        )
    missing = [k for k in REQUIRED_KEYS if k not in config]
    if missing:
        raise ConfigError(f"config key {missing[0]!r} is required (required keys: {', '.join(REQUIRED_KEYS)})")
    if not isinstance(config["grid"], dict):
        from .grid import GRID_KEYS

        raise ConfigError(f"config key 'grid' must be a mapping of {', '.join(GRID_KEYS)} -> value or list")
    return config


def sweep_arguments(config: dict) -> dict:
    """The config's values as keyword arguments of :func:`fpulib.scale.sweep.sweep`, ``grid`` a checked :class:`~fpulib.scale.grid.SweepGrid`.

    ``grid``'s values are checked here (:class:`ConfigError` naming ``grid``); the other values by
    :func:`fpulib.scale.sweep.check_arguments`, which this does not call.
    """
    from .grid import SweepGrid

    try:
        grid = SweepGrid(config["grid"])
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"config key 'grid': {exc}") from exc
    return {**{k: v for k, v in config.items() if k != "grid"}, "grid": grid}

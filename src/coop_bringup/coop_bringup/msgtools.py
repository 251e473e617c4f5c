"""Generic helpers over rosidl Python message classes (rosidl_runtime_py is not on PyPI here).

* :func:`import_type` turns ``"pkg/msg/Type"`` (or ``"pkg/srv/Type"``, ``"pkg/Type"``) into the class.
* :func:`to_plain` converts a message to nested dicts/lists/floats (for JSON, comparisons, reports).
* :func:`fill_random` sets every field of a message to a seeded random, valid value (for round-trip tests).
* :func:`interface_names` lists the interfaces a package exports through the ament index.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import numpy as np
from rosidl_parser import definition as d


def import_type(name: str) -> type:
    """The Python class of an interface ``pkg/msg/Type`` (``msg`` assumed for ``pkg/Type``)."""
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise ValueError(f"interface name {name!r}: expected 'package/msg/Type'")
    pkg, kind, typ = parts
    module = importlib.import_module(f"{pkg}.{kind}")
    try:
        return getattr(module, typ)
    except AttributeError as exc:
        raise ValueError(f"interface name {name!r}: {pkg}.{kind} has no {typ}") from exc


def type_name(msg_or_cls: Any) -> str:
    """``pkg/msg/Type`` of a message instance or class."""
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    pkg, kind = cls.__module__.split(".")[:2]
    return f"{pkg}/{kind}/{cls.__name__}"


def interface_names(package: str) -> list[str]:
    """``pkg/msg/X`` and ``pkg/srv/Y`` names a package registered in the ament index."""
    from ament_index_python.packages import get_package_share_directory

    share = Path(get_package_share_directory(package))
    names = []
    for kind in ("msg", "srv"):
        for path in sorted((share / kind).glob("*.idl")):
            names.append(f"{package}/{kind}/{path.stem}")
    return names


def to_plain(msg: Any) -> Any:
    """Nested dict of a message (arrays -> lists, bytes -> lists of ints)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)):
        return [to_plain(v) for v in msg]
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if hasattr(msg, "tolist"):  # array.array
        return msg.tolist()
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def fill_random(msg: Any, rng: np.random.Generator, seq_len: int = 3) -> Any:
    """Set every field of ``msg`` to a random valid value (recursively); returns ``msg``."""
    for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
        setattr(msg, name, _random_value(slot, getattr(msg, name), rng, seq_len))
    return msg


def _random_value(slot: d.AbstractType, current: Any, rng: np.random.Generator, n: int) -> Any:
    if isinstance(slot, d.NamespacedType):
        return fill_random(type(current)(), rng, n)
    if isinstance(slot, (d.AbstractString, d.AbstractWString)):
        return "".join(rng.choice(list("abcxyz_019 ")) for _ in range(int(rng.integers(0, 12))))
    if isinstance(slot, d.BasicType):
        return _random_basic(slot.typename, rng)
    if isinstance(slot, d.AbstractNestedType):
        size = slot.size if isinstance(slot, d.Array) else int(rng.integers(1, n + 1))
        if isinstance(slot, d.BoundedSequence):
            size = min(size, slot.maximum_size)
        inner = slot.value_type
        if isinstance(inner, d.NamespacedType):
            cls = _class_of(inner)
            return [fill_random(cls(), rng, n) for _ in range(size)]
        if isinstance(inner, (d.AbstractString, d.AbstractWString)):
            return [_random_value(inner, "", rng, n) for _ in range(size)]
        values = [_random_basic(inner.typename, rng) for _ in range(size)]
        if inner.typename in ("float", "double"):
            return np.array(values, dtype=np.float32 if inner.typename == "float" else np.float64)
        if inner.typename in ("octet",):
            return [bytes([v[0]]) if isinstance(v, bytes) else v for v in values]
        if inner.typename.startswith(("int", "uint")):
            return np.array(values, dtype=_NUMPY_INT[inner.typename])
        return values
    raise TypeError(f"unsupported slot type {slot!r}")


_NUMPY_INT = {"int8": np.int8, "uint8": np.uint8, "int16": np.int16, "uint16": np.uint16,
              "int32": np.int32, "uint32": np.uint32, "int64": np.int64, "uint64": np.uint64}


def _random_basic(typename: str, rng: np.random.Generator) -> Any:
    if typename in ("float", "double"):
        value = float(rng.normal(0.0, 100.0))
        return float(np.float32(value)) if typename == "float" else value
    if typename == "boolean":
        return bool(rng.integers(0, 2))
    if typename == "octet":
        return bytes([int(rng.integers(0, 256))])
    if typename in ("char", "uint8", "byte"):
        return int(rng.integers(0, 256))
    if typename in _NUMPY_INT:
        info = np.iinfo(_NUMPY_INT[typename])
        return int(rng.integers(info.min, info.max, dtype=np.int64 if info.max < 2**63 else np.uint64))
    raise TypeError(f"unsupported basic type {typename!r}")


def _class_of(ns: d.NamespacedType) -> type:
    return import_type("/".join([*ns.namespaces, ns.name]))

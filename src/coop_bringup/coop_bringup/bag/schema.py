"""Message definitions and type hashes of ROS 2 interfaces, read from the installed interface files.

MCAP ``ros2msg`` schema data (MCAP registry, "ros2msg Data Format", same as ``ros1msg``) is the
root type's ``.msg`` text followed by every dependency, each introduced by a line of 80 ``=``
and a line ``MSG: <pkg>/<Type>``. rosbag2 (``LocalMessageDefinitionSource``) builds it this way,
and :func:`message_definition` reproduces its choices so the bytes are the same:

* the text of every type is the installed file ``share/<pkg>/msg/<Type>.msg`` found through the
  ament index (``AMENT_PREFIX_PATH``; the venv's ROS wheels and coop's ``install/`` alike);
* the dependencies of one text are the non-primitive field types, unqualified names taken as the
  text's own package, visited in sorted order, depth first, each type once for the whole
  definition; a dependency block is ``"\\n" + "=" * 80 + "\\n" + "MSG: pkg/Type\\n" + text``;
* a type without a ``.msg`` (an interface written in IDL) falls back to ``ros2idl`` with
  ``IDL: pkg/msg/Type`` blocks of ``.idl`` files, the root one included.

The type hash (REP 2011 ``RIHS01_<sha256>``) is the one rosidl generated into
``share/<pkg>/msg/<Type>.json``; the recorder prefers the hash the publishers announce on the graph
(the same value for the same installed type; the tests check that they agree).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from coop_estimator.errors import ConfigurationError

DELIMITER = "=" * 80
"""The separator line between the definitions of a ``ros2msg`` / ``ros2idl`` schema."""

PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
"""Field types of the ``.msg`` language that are not messages (``wstring`` included here)."""

_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_2 = re.compile(rf"^({_NAME})/({_NAME})$")
_TYPE_3 = re.compile(rf"^({_NAME})/({_NAME})/({_NAME})$")
_CONSTANT = re.compile(r"^\S+\s+[A-Za-z][A-Za-z0-9_]*\s*=")
_IDL_INCLUDE = re.compile(r'^#include\s+["<]([A-Za-z0-9_/]+)\.idl[">]', re.MULTILINE)


@dataclass(frozen=True)
class MessageDefinition:
    """The schema of one topic type.

    Attributes:
        type_name: ``pkg/msg/Type`` (the MCAP schema name rosbag2 writes).
        encoding: ``ros2msg`` or ``ros2idl``.
        text: the full concatenated definition (root first, then the dependency blocks).
        dependencies: dependency names in the order their blocks appear (``pkg/Type`` for msg).
    """

    type_name: str
    encoding: str
    text: str
    dependencies: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.encoding not in ("ros2msg", "ros2idl"):
            raise ConfigurationError("MessageDefinition.encoding", self.encoding, "'ros2msg' or 'ros2idl'")


def split_type_name(name: str) -> tuple[str, str, str]:
    """``(package, namespace, Type)`` of ``pkg/Type`` (namespace ``msg``) or ``pkg/ns/Type``.

    Raises:
        ConfigurationError: ``name`` is not a ROS interface name.
    """
    if isinstance(name, str):
        if m := _TYPE_3.match(name):
            return m.group(1), m.group(2), m.group(3)
        if m := _TYPE_2.match(name):
            return m.group(1), "msg", m.group(2)
    raise ConfigurationError("type_name", name, "an interface name 'package/msg/Type' or 'package/Type'")


def normalize_type_name(name: str) -> str:
    """``pkg/msg/Type`` for ``pkg/Type`` or ``pkg/msg/Type``."""
    return "/".join(split_type_name(name))


def interface_file(type_name: str, extension: str) -> Path:
    """``<share of pkg>/<ns>/<Type><extension>`` through the ament index (the file may not exist).

    Raises:
        ConfigurationError: the package is not in the ament index.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    pkg, ns, typ = split_type_name(type_name)
    try:
        share = Path(get_package_share_directory(pkg))
    except PackageNotFoundError as exc:
        raise ConfigurationError("type_name", type_name,
                                 f"a type of a package in the ament index (AMENT_PREFIX_PATH); "
                                 f"package {pkg!r} not found") from exc
    return share / ns / f"{typ}{extension}"


def msg_dependencies(text: str, package: str) -> list[str]:
    """Sorted, distinct non-primitive field types of a ``.msg`` text, as ``pkg/Type``.

    A field line is ``<type>[array suffix] <name> [default]``; comments (``#`` to the end of the
    line) and blank lines are skipped; constants have primitive types so they never count.
    """
    found: set[str] = set()
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        token = re.split(r"[\s\[<]", line, maxsplit=1)[0]
        if not token or token in PRIMITIVE_TYPES:
            continue
        found.add(token if "/" in token else f"{package}/{token}")
    return sorted(found)


def first_field_type(text: str, package: str) -> str | None:
    """Type (``pkg/Type`` for messages) of the first field of a ``.msg`` text, constants skipped."""
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or _CONSTANT.match(line):
            continue
        token = re.split(r"[\s\[<]", line, maxsplit=1)[0]
        return token if token in PRIMITIVE_TYPES or "/" in token else f"{package}/{token}"
    return None


def _read(path: Path) -> str:
    return path.read_text(encoding="utf-8")


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> MessageDefinition:
    """The full ``ros2msg`` (or, without ``.msg`` files, ``ros2idl``) definition of ``type_name``.

    Raises:
        ConfigurationError: the type (or one of its dependencies) has no interface file.
    """
    root = normalize_type_name(type_name)
    root_msg = interface_file(root, ".msg")
    if root_msg.is_file():
        return _build_msg(root)
    if interface_file(root, ".idl").is_file():
        return _build_idl(root)
    raise ConfigurationError("type_name", type_name,
                             f"an installed interface; neither {root_msg} nor its .idl exists")


def _build_msg(root: str) -> MessageDefinition:
    seen: set[str] = set()
    order: list[str] = []

    def text_of(name: str) -> str:
        path = interface_file(name, ".msg")
        if not path.is_file():
            raise ConfigurationError("type_name", name, f"a message with a .msg file ({path} missing)")
        return _read(path)

    def append(name: str, depth: int) -> str:
        if depth > 50:
            raise ConfigurationError("type_name", root, "a definition with fewer than 50 nesting levels")
        pkg = split_type_name(name)[0]
        text = text_of(name)
        out = [text]
        for dep in msg_dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                order.append(dep)
                out.append(f"\n{DELIMITER}\nMSG: {dep}\n")
                out.append(append(dep, depth + 1))
        return "".join(out)

    text = append(root, 0)
    return MessageDefinition(root, "ros2msg", text, tuple(order))


def _build_idl(root: str) -> MessageDefinition:
    seen: set[str] = set()
    order: list[str] = []

    def append(name: str, depth: int) -> str:
        if depth > 50:
            raise ConfigurationError("type_name", root, "a definition with fewer than 50 nesting levels")
        path = interface_file(name, ".idl")
        if not path.is_file():
            raise ConfigurationError("type_name", name, f"an interface with an .idl file ({path} missing)")
        text = _read(path)
        out = [text]
        for dep in sorted(set(_IDL_INCLUDE.findall(text))):
            if dep not in seen:
                seen.add(dep)
                order.append(dep)
                out.append(f"\n{DELIMITER}\nIDL: {dep}\n")
                out.append(append(dep, depth + 1))
        return "".join(out)

    text = f"{DELIMITER}\nIDL: {root}\n" + append(root, 0)
    return MessageDefinition(root, "ros2idl", text, tuple(order))


def split_definition(text: str) -> list[tuple[str, str]]:
    """``[(type name, text), ...]`` of a concatenated schema; the root comes first with name ``""``
    (``ros2msg``) or its ``IDL:`` name (``ros2idl``). Used to register types in other libraries."""
    blocks: list[tuple[str, str]] = []
    name = ""
    body: list[str] = []
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        if lines[i] == DELIMITER and i + 1 < len(lines) and lines[i + 1].startswith(("MSG: ", "IDL: ")):
            if i > 0:
                blocks.append((name, "\n".join(body)))
            name = lines[i + 1][5:].strip()
            body = []
            i += 2
            continue
        body.append(lines[i])
        i += 1
    blocks.append((name, "\n".join(body)))
    return blocks


@lru_cache(maxsize=None)
def type_description_hash(type_name: str) -> str:
    """REP 2011 type hash ``RIHS01_<64 hex>`` rosidl generated for ``type_name``.

    Raises:
        ConfigurationError: no ``share/<pkg>/<ns>/<Type>.json`` or no hash of that type in it.
    """
    root = normalize_type_name(type_name)
    path = interface_file(root, ".json")
    try:
        doc = json.loads(_read(path))
    except (OSError, ValueError) as exc:
        raise ConfigurationError("type_name", type_name,
                                 f"a type with a rosidl type description file ({path}: {exc})") from exc
    for entry in doc.get("type_hashes", []):
        if entry.get("type_name") == root:
            return str(entry["hash_string"])
    raise ConfigurationError("type_name", type_name, f"a type whose hash is listed in {path}")


def header_stamp_offset(definition: MessageDefinition) -> int | None:
    """Byte offset of ``header.stamp`` in the CDR payload when the type starts with a
    ``std_msgs/Header`` (4: right after the 4-byte encapsulation header), else ``None``."""
    if definition.encoding != "ros2msg":
        return None
    root_text = split_definition(definition.text)[0][1]
    pkg = split_type_name(definition.type_name)[0]
    return 4 if first_field_type(root_text, pkg) == "std_msgs/Header" else None

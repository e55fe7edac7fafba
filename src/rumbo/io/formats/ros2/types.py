"""The message types of a bag, parsed once per set of definitions.

rosbags' ``AnyReader`` parses every connection's embedded definition and compiles a fresh
deserializer for each type at every open, about 0.1 s per message type. This module
parses only the definitions of the topics rumbo reads, and keeps the typestore (with its
compiled deserializers) for the next bag with the same definitions; a bag without
embedded definitions uses ROS 2 Humble's.
"""

from __future__ import annotations

__all__ = ["typestore_for"]

#: Definitions (msgtype, format, text) of the topics read → their typestore, filled on use.
_STORES: dict[tuple, object] = {}
_MOST = 32
_SEPARATOR = "=" * 80 + "\n"


def _types(msgtype: str, kind: str, data: str) -> dict:
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    if kind == "MSG":
        return get_types_from_msg(data, msgtype)
    types: dict = {}
    if data.startswith(f"{_SEPARATOR}IDL: "):  # several IDL files, each after a header line
        for part in data.split(_SEPARATOR)[1:]:
            types.update(get_types_from_idl(part.split("\n", 1)[1] if "\n" in part else ""))
    else:
        types.update(get_types_from_idl(data))
    return types


def typestore_for(connections) -> object:
    """A typestore that deserializes the messages of ``connections``: from their embedded
    definitions, or ROS 2 Humble's when a bag has none."""
    from rosbags.typesys import Stores, get_typestore

    key = tuple(sorted({(c.msgtype, c.msgdef.format.name, c.msgdef.data) for c in connections}))
    if key not in _STORES:
        types: dict = {}
        for msgtype, kind, data in key:
            if kind != "NONE":
                types.update(_types(msgtype, kind, data))
        undefined = any(kind == "NONE" for _, kind, _ in key)
        store = get_typestore(Stores.ROS2_HUMBLE if undefined else Stores.EMPTY)
        if types:
            store.register(types)
        if len(_STORES) >= _MOST:
            _STORES.clear()
        _STORES[key] = store
    return _STORES[key]

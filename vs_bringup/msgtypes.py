"""Import a ROS message class from its type name (``pkg/msg/Type`` or ``pkg/Type``) — what
``rosidl_runtime_py.utilities.get_message`` does, which is not on PyPI."""

from __future__ import annotations

import importlib
from typing import Any


def get_message(type_name: str) -> Any:
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"message type must look like 'pkg/msg/Type', got {type_name!r}")
    pkg, sub, cls = parts
    try:
        module = importlib.import_module(f"{pkg}.{sub}")
        return getattr(module, cls)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"unknown message type {type_name!r}: {exc}") from None


def type_name(msg_or_cls: Any) -> str:
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    pkg = cls.__module__.split(".")[0]
    return f"{pkg}/msg/{cls.__name__}"


def to_dict(msg: Any, max_array: int = 16) -> Any:
    """A message as plain Python data (arrays longer than ``max_array`` are summarised)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_dict(getattr(msg, f), max_array) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray, memoryview)) or (hasattr(msg, "__len__") and hasattr(msg, "dtype")):
        n = len(msg)
        if n > max_array:
            return f"<{n} values>"
        return [to_dict(v, max_array) for v in list(msg)]
    if isinstance(msg, (list, tuple)):
        if len(msg) > max_array:
            return f"<{len(msg)} values>"
        return [to_dict(v, max_array) for v in msg]
    if hasattr(msg, "item"):
        return msg.item()
    return msg

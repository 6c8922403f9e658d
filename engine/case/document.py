"""The case document as JSON: read from a file's bytes, written in one canonical form for hashing, and edited
one dotted key at a time (the CLI's --set, the sweeps, the dashboard's inputs).
"""
from __future__ import annotations

import copy
import json

from engine.case.schema import COMPONENT_KEYS, SCHEMA, SCHEMA_HYDRAULICS, SCHEMA_TOOL_ITEM
from engine.errors import InputError

MAX_CASE_BYTES = 10 * 2**20  # a case file (with its survey inline: 50 000 stations take about 3 MB)


def canonical_json(doc) -> str:
    """`doc` as compact JSON with sorted keys: equal documents give equal text (and equal hashes)."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"))


def case_json(data: bytes, name: str):
    """The JSON document in a case file's bytes (UTF-8, or UTF-16 with a byte-order mark); InputError if the
    bytes are not JSON text, nest too deeply or hold an integer too long to read."""
    if len(data) > MAX_CASE_BYTES:
        raise InputError(f"case file {name}: {len(data) / 2**20:.1f} MB; the limit is {MAX_CASE_BYTES // 2**20} MB")
    try:
        text = data.decode("utf-16") if data.startswith((b"\xff\xfe", b"\xfe\xff")) else data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"case file {name}: not UTF-8 text (byte {exc.start + 1}); save it as UTF-8") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"case file {name}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") \
            from None
    except RecursionError:
        raise InputError(f"case file {name}: the JSON nests too deeply") from None
    except ValueError:  # Python refuses integers of more than 4300 digits
        raise InputError(f"case file {name}: holds a number too long to read (over 4300 digits)") from None


def set_in_document(doc: dict, dotted_key: str, value) -> dict:
    """Copy of `doc` with `dotted_key` (e.g. 'drilling.wob' or 'string.2.length') set to `value`."""
    doc = copy.deepcopy(doc)
    shown = dotted_key[:80]
    parts = dotted_key.split(".")
    node = doc
    for j, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise InputError(f"{shown}: {'.'.join(parts[:j + 1])} is not an index of the list", key=shown)
            node = node[int(part)]
        elif isinstance(node, dict) and part in node and isinstance(node[part], (dict, list)):
            node = node[part]
        elif isinstance(node, dict) and part not in node and (
                (j == 0 and part in SCHEMA) or (j == 1 and parts[0] == "oscillator" and part == "hydraulics")
                or (j == 2 and parts[0] == "oscillators" and part == "hydraulics")):
            node[part] = {}  # an optional section the case does not have yet
            node = node[part]
        else:
            raise InputError(f"{shown}: unknown key {'.'.join(parts[:j + 1])!r}", key=shown)
    last = parts[-1]
    if isinstance(node, list) or not isinstance(node, dict):
        raise InputError(f"{shown}: not a settable key", key=shown)
    allowed = COMPONENT_KEYS if parts[0] == "string" else SCHEMA.get(parts[0], {"bit_depth": None, "name": None})
    if parts[0] == "oscillators":  # an item of the list of tools: oscillators.<i>.<key>
        allowed = SCHEMA_TOOL_ITEM if len(parts) == 3 else {}
    if (parts[:2] == ["oscillator", "hydraulics"] and len(parts) == 3) or \
            (parts[0] == "oscillators" and parts[2:3] == ["hydraulics"] and len(parts) == 4):
        allowed = SCHEMA_HYDRAULICS
    if last not in allowed and not (len(parts) == 1 and last in ("bit_depth", "name")):
        raise InputError(f"{shown}: unknown key", key=shown)
    if parts[0] == "string" and last in ("length", "joints", "joint_length", "to_surface"):
        # A component's length is given one way: setting one form drops the others (joints and joint_length
        # are one form together).
        keep = {"joints": ("joint_length",), "joint_length": ("joints",)}.get(last, ())
        for k in ("length", "joints", "joint_length", "to_surface"):
            if k != last and k not in keep:
                node.pop(k, None)
    if value is None or (isinstance(value, str) and value.strip().lower() in ("none", "null")):
        node.pop(last, None)  # back to the default / derived value (e.g. the frequency from the flow rate)
        return doc
    node[last] = value
    return doc

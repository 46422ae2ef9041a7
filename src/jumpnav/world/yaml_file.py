"""The one YAML reader of jumpnav: a safe loader that refuses what a hand-written file never needs.

Every YAML file the project reads goes through :func:`read_yaml_file` (or :func:`parse_yaml`
for text already in memory), and :func:`dump_yaml` writes what it can read back. On top of PyYAML's ``SafeLoader`` (no Python objects) it:

* refuses duplicate mapping keys, which plain YAML silently resolves as "the last one wins";
* refuses anchors, aliases and merge keys (``&a`` / ``*a`` / ``<<``): a few hundred bytes of
  nested aliases expand to millions of nodes (an "alias bomb"), and a settings file has no use
  for them;
* reads numbers in exponent form without a dot (``1e-1``, ``2E3``) as floats, as YAML 1.2 and
  every other reader do (YAML 1.1's float pattern requires a dot, so PyYAML returns a string);
* refuses files that are not UTF-8 text or larger than :data:`MAX_YAML_BYTES`, and directories.

Every error is a :class:`~jumpnav.errors.ParameterError` on one line naming the file (and
the line of the offending node).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from jumpnav.errors import ParameterError

MAX_YAML_BYTES = 1_000_000
"""Largest YAML file read [bytes]: world and map files are a few kilobytes."""

_FLOAT = re.compile(r"""^(?:
      [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    | [-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
    | [-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    | [-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
    | [-+]?\.(?:inf|Inf|INF)
    | \.(?:nan|NaN|NAN)
    )$""", re.X)
"""YAML 1.1's float pattern with the dot made optional before an exponent (``1e-1``)."""


class StrictLoader(yaml.SafeLoader):
    """``SafeLoader`` without anchors, aliases or duplicate keys, reading ``1e-1`` as a float."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            kind = "alias *" if isinstance(event, yaml.AliasEvent) else "anchor &"
            raise _Refused(f"YAML {kind}{event.anchor} at line {event.start_mark.line + 1}: anchors and "
                           "aliases are not allowed (write the values out)")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise _Refused(f"merge key << at line {key_node.start_mark.line + 1}: merge keys are not allowed")
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise _Refused(f"unhashable mapping key at line {key_node.start_mark.line + 1}") from None
            if key in seen:
                raise _Refused(f"duplicate key {short_repr(key)} at line {key_node.start_mark.line + 1} "
                               f"(first at line {seen[key]})")
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


# The float resolver is appended after PyYAML's own ones; it only decides strings that no
# earlier resolver (int, bool, null, YAML 1.1 float) matched.
StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


class _Refused(Exception):
    """A construct the strict loader refuses (turned into a ParameterError naming the file)."""


def short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters, so that an error message stays one short line."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text with :class:`StrictLoader`; ``source`` names the text in error messages."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 -- StrictLoader derives from SafeLoader
    except _Refused as e:
        raise ParameterError(f"{source}: {e}") from None
    except yaml.MarkedYAMLError as e:
        where = f" at line {e.problem_mark.line + 1}, column {e.problem_mark.column + 1}" if e.problem_mark else ""
        what = " ".join(s for s in (e.context, e.problem) if s)
        raise ParameterError(f"{source}: not valid YAML{where}: {what}") from None
    except yaml.YAMLError as e:
        raise ParameterError(f"{source}: not valid YAML: {short_repr(str(e), 200)}") from None


class _NoAliasDumper(yaml.SafeDumper):
    """``SafeDumper`` that writes a repeated object out again instead of as an alias, so that
    what it writes is readable by :class:`StrictLoader`."""

    def ignore_aliases(self, data) -> bool:
        return True


def dump_yaml(obj: Any) -> str:
    """YAML text of plain data (mappings in insertion order, no anchors or aliases)."""
    return yaml.dump(obj, Dumper=_NoAliasDumper, sort_keys=False)


def read_yaml_file(path: str | Path, what: str = "YAML file") -> Any:
    """Read and parse one YAML file; ``what`` ("world file", ...) names it in error messages.

    Raises:
        ParameterError: the file is missing, a directory, too large, not UTF-8 text, not valid
            YAML, or uses a construct :class:`StrictLoader` refuses.
    """
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"cannot read {what} {path}: it is a directory")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_YAML_BYTES + 1)
    except OSError as e:
        raise ParameterError(f"cannot read {what} {path}: {e.strerror or e}") from None
    if len(data) > MAX_YAML_BYTES:
        raise ParameterError(f"{path}: {what} larger than {MAX_YAML_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ParameterError(f"{path}: {what} is not UTF-8 text (byte {e.start}: {data[e.start:e.start + 1]!r}); "
                             "is it a binary file?") from None
    if "\x00" in text:
        raise ParameterError(f"{path}: {what} contains NUL bytes; is it a binary file?")
    return parse_yaml(text, str(path))

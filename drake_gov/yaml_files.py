"""Reading YAML files against dataclass schemas, with errors that name the entry and its line.

``load_typed`` is ``pydrake.common.yaml.yaml_load_typed`` behind a check of its own: the file
is composed once (PyYAML's nodes keep tags and lines) and walked against the schema, so that
an unknown key, a duplicate key, a tag where none is taken or a number where an integer is
expected is one line naming the entry, the line, what is accepted there and, for a close
match, "did you mean". Whatever passes the walk and still fails yaml_load_typed is reported
with the entry that fails alone (``locate_entry``).
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import types
import typing

import yaml
from pydrake.common.yaml import yaml_load_typed

#: YAML's own tags (an untagged node has one of these).
_PLAIN = "tag:yaml.org,2002:"
#: Entries whose wrong key or tag has a known right form: {(schema name, what was written): hint}.
HINTS = {
    ("RobotEntry", "tag"): "a campaign's robot entry takes no tag (the form of earlier versions): write "
                           "{{robot: !{tag} {{...}}, orders: [...], predictions: [...]}} (the kind's own settings "
                           "under robot:)",
}


def _line(node) -> str:
    return f" (line {node.start_mark.line + 1})"


def _members(annotation) -> tuple:
    """The dataclass members of an Optional / Union annotation, or (annotation,)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Union or origin is types.UnionType:
        return tuple(a for a in typing.get_args(annotation) if a is not type(None))
    return (annotation,)


def _fields(schema) -> dict:
    """{field name: type} of a dataclass schema (Drake's SimulatorConfig: its __fields__)."""
    if dataclasses.is_dataclass(schema):
        return typing.get_type_hints(schema)
    declared = getattr(schema, "__fields__", None)  # pydrake's own config structs
    if declared is not None:
        return {f.name: f.type for f in declared}
    return {}


def _tag_of(node) -> str | None:
    return None if node.tag.startswith(_PLAIN) else node.tag.lstrip("!")


def _walk(node, annotation, where: str) -> str | None:
    """The first problem of ``node`` against ``annotation`` as "ENTRY (line L): reason", or None."""
    if isinstance(node, yaml.ScalarNode) and node.tag == _PLAIN + "null":
        return None
    members = _members(annotation)
    origin = typing.get_origin(annotation)
    if origin is list:
        if isinstance(node, yaml.SequenceNode):
            (item,) = typing.get_args(annotation) or (typing.Any,)
            for i, child in enumerate(node.value):
                problem = _walk(child, item, f"{where}[{i}]")
                if problem:
                    return problem
        return None
    schemas = [m for m in members if _fields(m)]
    if schemas:
        return _walk_mapping(node, schemas, where)
    if members == (int,) and isinstance(node, yaml.ScalarNode) and node.tag == _PLAIN + "float":
        return f"{where}{_line(node)}: expected an integer, got {node.value}"
    return None


def _walk_mapping(node, schemas: list, where: str) -> str | None:
    tag = _tag_of(node)
    names = [s.__name__ for s in schemas]
    if tag is None:
        schema = schemas[0]
    elif tag in names:
        schema = schemas[names.index(tag)]
    elif len(schemas) == 1:
        hint = HINTS.get((names[0], "tag"))
        return f"{where}{_line(node)}: " + (hint.format(tag=tag) if hint else f"takes no tag here, got !{tag}")
    else:
        return None  # an unknown tag among several: yaml_load_typed's message names them (load_typed)
    if not isinstance(node, yaml.MappingNode):
        return None
    fields = _fields(schema)
    label = f" for !{schema.__name__}" if len(schemas) > 1 else ""
    seen = set()
    for key_node, value_node in node.value:
        key = key_node.value
        entry = f"{where}.{key}" if where else key
        if key in seen:
            return f"{entry}{_line(key_node)}: given twice{label}: a key may appear once"
        seen.add(key)
        if key not in fields:
            what = f"{where}{_line(key_node)}: unknown key {key!r}" if where else f"{key}{_line(key_node)}: unknown key"
            return f"{what}{label}{_did_you_mean(key, fields)}: expected one of {', '.join(fields)}"
        problem = _walk(value_node, fields[key], entry)
        if problem:
            return problem
    return None


def _did_you_mean(key: str, accepted) -> str:
    close = difflib.get_close_matches(key, list(accepted), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_entries(text: str, schema, source: str, error) -> None:
    """Raises ``error`` "SOURCE: ENTRY (line L): reason" for the first unknown or duplicate key,
    misplaced tag or non-integer where an integer is expected (see the module docstring)."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)  # nodes keep duplicate keys: _walk finds them
    except yaml.YAMLError:
        return  # _parse reports syntax errors
    if root is None:
        return
    problem = _walk(root, schema, "")
    if problem:
        raise error(f"{source}: {problem}")


def load_typed(schema, text: str, source: str, error, list_entries: tuple = (), tags: dict | None = None):
    """``yaml_load_typed`` of ``text`` against a dataclass schema, with errors that name the entry.

    Args:
        list_entries: top-level keys whose value must be a list.
        tags: {top-level key: accepted tag names}, for an unknown tag's message.

    Raises:
        error: "SOURCE: ENTRY (line L): reason".
    """
    root = parse(text, source, error)
    for key in list_entries:
        if key in root and root[key] is not None and not isinstance(root[key], list):
            line = entry_lines(text).get(key, "")
            raise error(f"{source}: {key}{line}: expected a list (one '- ' item per entry), "
                        f"got a single {type(root[key]).__name__}")
    check_entries(text, schema, source, error)
    try:
        return yaml_load_typed(schema=schema, data=text)
    except Exception as failure:  # noqa: BLE001 (the yaml loader raises several kinds)
        reason = str(failure).strip().splitlines()[0] if str(failure).strip() else type(failure).__name__
        entry = locate_entry(text, schema)
        tag = re.search(r"type tag value '(\w+)' did not match", reason)
        if tag:
            key = entry.split("[")[0].split(" ")[0].rstrip(":")
            choices = ", ".join(f"!{t}" for t in (tags or {}).get(key, ()))
            reason = f"unknown tag !{tag.group(1)}" + (f": expected one of {choices}" if choices else "")
        raise error(f"{source}: {entry}{reason}") from None


def parse(text: str, source: str, error) -> dict:
    """The plain YAML data of ``text``, or ``error`` naming the line and column of a
    syntax error (and the tab that caused it), an empty file or a top level that is
    not a mapping."""

    class _AnyTags(yaml.SafeLoader):
        """Reads any !Tag as its plain value (the schema checks the tags next)."""

    _AnyTags.add_multi_constructor("!", lambda loader, suffix, node: (
        loader.construct_mapping(node) if isinstance(node, yaml.MappingNode) else
        loader.construct_sequence(node) if isinstance(node, yaml.SequenceNode) else
        loader.construct_scalar(node)))
    try:
        data = yaml.load(text, Loader=_AnyTags)  # noqa: S506 (a SafeLoader subclass)
    except yaml.MarkedYAMLError as failure:
        mark = failure.problem_mark or failure.context_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = failure.problem or failure.context or "not valid YAML"
        line = text.splitlines()[mark.line] if mark is not None and mark.line < len(text.splitlines()) else ""
        hint = "; YAML indents with spaces, not tabs" if "\t" in line or "\\t" in problem else ""
        raise error(f"{source}{where}: YAML syntax error: {problem}{hint}") from None
    except yaml.YAMLError as failure:
        raise error(f"{source}: YAML syntax error: {failure}") from None
    if data is None:
        raise error(f"{source}: the file is empty: expected a scenario (robot_radius, path or start "
                    "and goal, ...; drake-gov scenario show cluttered prints an example)")
    if not isinstance(data, dict):
        raise error(f"{source}: expected entries (key: value) at the top level, got a "
                    f"{type(data).__name__}")
    return data


def locate_entry(text: str, schema) -> str:
    """The entry of ``text`` that fails to load alone, as "key[i] (line L): ", or ""."""

    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return ""
    if not isinstance(root, yaml.MappingNode):
        return ""

    def fails(key_node, value_node) -> bool:
        one = yaml.MappingNode("tag:yaml.org,2002:map", [(key_node, value_node)])
        try:
            yaml_load_typed(schema=schema, data=yaml.serialize(one))
        except Exception:  # noqa: BLE001 (any failure locates the entry)
            return True
        return False

    for key_node, value_node in root.value:
        if not fails(key_node, value_node):
            continue
        if isinstance(value_node, yaml.SequenceNode):
            for i, item in enumerate(value_node.value):
                if fails(key_node, yaml.SequenceNode("tag:yaml.org,2002:seq", [item])):
                    return f"{key_node.value}[{i}]{_line(item)}: "
        return f"{key_node.value}{_line(key_node)}: "
    return ""


def entry_lines(text: str) -> dict:
    """{"obstacles[3]": " (line 12)", ...} for the top-level and list entries of a file."""

    lines = {}
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return lines
    if isinstance(root, yaml.MappingNode):
        for key_node, value_node in root.value:
            lines[key_node.value] = _line(key_node)
            if isinstance(value_node, yaml.SequenceNode):
                for i, item in enumerate(value_node.value):
                    lines[f"{key_node.value}[{i}]"] = _line(item)
    return lines


def read_text(path, what: str, error) -> str:
    """The text of a file, or ``error`` "PATH: cannot read the WHAT file"."""
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError as failure:
        raise error(f"{path}: cannot read the {what} file ({failure.strerror})") from None


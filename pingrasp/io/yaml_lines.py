"""YAML with line numbers, read safely and within bounds (grasp files and target files).

``parse_yaml`` returns plain dicts and lists that remember the line of each key and item (:class:`LineDict`,
:class:`LineList`) so that every error can name the line. It uses PyYAML's safe loader (no Python tags),
libyaml's C parser when it is installed (the pure-Python one took minutes on large files), refuses duplicate
keys, and bounds what a hostile file can cost: its size (:data:`MAX_BYTES`), its nesting depth
(:data:`MAX_DEPTH`) and the number of values it holds or expands to through aliases (:data:`MAX_NODES`).
"""

from __future__ import annotations

import yaml

from ..errors import GraspFileError

__all__ = ["LineDict", "LineList", "parse_yaml", "MAX_BYTES", "MAX_DEPTH", "MAX_NODES"]

#: Largest grasp or target file read (a grasp file is a few kB).
MAX_BYTES = 5_000_000
#: Deepest nesting of mappings and sequences.
MAX_DEPTH = 50
#: Most nodes, counted twice: as the parser composes them (PyYAML resolves every node's tag in Python, ~20 µs
#: each: a 5 MB file of one-character list items took 45 s) and as they are constructed, every use of an alias
#: included (a "billion laughs" alias pyramid stops here). The largest example grasp file has under 2,000.
MAX_NODES = 100_000

_BASE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class LineDict(dict):
    """A mapping that remembers the line (1-based) of each key in ``lines``."""

    lines: dict


class LineList(list):
    """A sequence that remembers the line (1-based) of each item in ``lines``."""

    lines: list


class _Limit(Exception):
    pass


class _Loader(_BASE):
    """Safe loader building LineDict/LineList, counting nodes (as composed, and as expanded through aliases) and
    nesting depth.

    PyYAML constructs an aliased subtree once and shares it, so an alias pyramid costs nothing to load; but any
    consumer that walks the data (``str()`` of a name, ``np.array`` of a matrix) expands it: 9 levels of 9
    aliases are 387 million values. Hence the expanded size is bounded, not only the number of nodes."""

    def __init__(self, stream):
        super().__init__(stream)
        self.weights = {}
        self.composed = 0
        self.depth = 0

    def resolve(self, kind, value, implicit):
        self.composed += 1     # called by the (C or Python) composer once per node
        if self.composed > MAX_NODES:
            raise _Limit(f"it has more than {MAX_NODES:,} values")
        return super().resolve(kind, value, implicit)

    def construct_object(self, node, deep=False):
        obj = super().construct_object(node, deep=deep)
        if node not in self.weights:   # the values this node stands for, every alias of a subtree counted in full
            if isinstance(node, yaml.SequenceNode):
                w = 1 + sum(self.weights.get(c, 1) for c in node.value)
            elif isinstance(node, yaml.MappingNode):
                w = 1 + sum(self.weights.get(k, 1) + self.weights.get(v, 1) for k, v in node.value)
            else:
                w = 1
            if w > MAX_NODES:
                raise _Limit(f"it expands to more than {MAX_NODES:,} values (aliases included)")
            self.weights[node] = w
        return obj


def _nested(fn):
    def wrapper(loader, node, deep=False):
        loader.depth += 1
        try:
            if loader.depth > MAX_DEPTH:
                raise _Limit(f"it nests deeper than {MAX_DEPTH} levels")
            return fn(loader, node)
        finally:
            loader.depth -= 1
    return wrapper


@_nested
def _mapping(loader, node):
    loader.flatten_mapping(node)
    out = LineDict()
    out.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError("while constructing a mapping", node.start_mark,
                                                    "found an unhashable key", key_node.start_mark) from None
        if key in out:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


@_nested
def _sequence(loader, node):
    out = LineList(loader.construct_object(child, deep=True) for child in node.value)
    out.lines = [child.start_mark.line + 1 for child in node.value]
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)


def parse_yaml(text: str, source: str):
    r"""Parse YAML text into LineDict/LineList/scalars; every problem is a :class:`GraspFileError` naming
    ``source`` (and the line, for syntax errors).

    Examples
    --------
    >>> d = parse_yaml("hand: jpl\ncontacts:\n  - {finger: f1}\n", "g.yaml")
    >>> d["hand"], d.lines["contacts"], d["contacts"].lines
    ('jpl', 2, [3])
    >>> parse_yaml("a: 1\na: 2\n", "g.yaml")
    Traceback (most recent call last):
    ...
    pingrasp.errors.GraspFileError: g.yaml, line 2 column 1: YAML syntax error: duplicate key 'a'
    """
    if len(text) > MAX_BYTES:
        raise GraspFileError(f"{source}: the file is {len(text) / 1e6:.1f} MB; grasp files are limited to "
                             f"{MAX_BYTES / 1e6:.0f} MB")
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except _Limit as exc:
        raise GraspFileError(f"{source}: refused: {exc}") from None
    except RecursionError:
        raise GraspFileError(f"{source}: refused: it nests too deeply") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f", line {mark.line + 1} column {mark.column + 1}" if mark is not None else ""
        what = " ".join(str(p) for p in (exc.context, exc.problem) if p)
        raise GraspFileError(f"{source}{where}: YAML syntax error: {what}") from None
    except yaml.YAMLError as exc:
        raise GraspFileError(f"{source}: YAML error: {exc}") from None

"""The one YAML reader of every input: run specs, sweep specs, ``--set`` values, thresholds.

PyYAML's ``safe_load`` executes no code, but it trusts the size of what it reads: a
deeply nested document overflows the recursive composer (RecursionError), and a few
lines of anchors and aliases ("billion laughs") stand for a structure of 10^9 nodes
that any later copy, JSON dump or validation expands in memory.  :func:`load_yaml`
refuses, before anything is built, a text longer than :data:`MAX_BYTES`, nesting deeper
than :data:`MAX_DEPTH` (counted on the parser's event stream, which is iterative), an
alias that refers to the node it is inside of, a mapping with the same key twice, a
value that does not convert to its type (``2026-13-45``, ``!!float abc``), and documents that stand for more than
:data:`MAX_NODES` nodes once every alias is expanded.  No real spec comes close to any of
these limits (the largest preset is a few kB, nested four deep).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

#: Longest YAML text read (characters): a spec or sweep is a few kB.
MAX_BYTES = 1 << 20
#: Deepest nesting of mappings and sequences (a run spec nests 2 deep, a sweep 5).
MAX_DEPTH = 50
#: Most nodes a document may stand for with every alias expanded.
MAX_NODES = 100_000


class YamlError(ValueError):
    """A YAML text that cannot be read or is refused by a limit; the message is one line."""


def _first_line(err: Exception) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def _check_depth(text: str) -> None:
    """YamlError if mappings and sequences nest deeper than MAX_DEPTH (event stream only)."""
    depth = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise YamlError(f"nested more than {MAX_DEPTH} deep")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def expanded_size(node: yaml.Node, memo: dict[int, int] | None = None, open_: set[int] | None = None) -> int:
    """Number of nodes ``node`` stands for with every alias expanded (a shared node counts
    every time it is used; each distinct node is visited once).  YamlError for an alias
    of a node that contains it (a recursive document) or above MAX_NODES."""
    memo = {} if memo is None else memo
    open_ = set() if open_ is None else open_
    key = id(node)
    if key in memo:
        return memo[key]
    if key in open_:
        raise YamlError("an alias refers to a node that contains it")
    open_.add(key)
    if isinstance(node, yaml.SequenceNode):
        size = 1 + sum(expanded_size(child, memo, open_) for child in node.value)
    elif isinstance(node, yaml.MappingNode):
        _check_unique_keys(node)
        size = 1 + sum(expanded_size(k, memo, open_) + expanded_size(v, memo, open_) for k, v in node.value)
    else:
        size = 1
    open_.discard(key)
    if size > MAX_NODES:
        raise YamlError(f"stands for more than {MAX_NODES:,} values once its aliases are expanded")
    memo[key] = size
    return size


def _check_unique_keys(node: yaml.MappingNode) -> None:
    """YamlError naming the key and its line when a mapping has the same key twice (PyYAML
    keeps the last one silently)."""
    seen: dict[tuple[str, str], int] = {}
    for key, _ in node.value:
        if not isinstance(key, yaml.ScalarNode) or key.tag == "tag:yaml.org,2002:merge":
            continue
        line = key.start_mark.line + 1
        if (key.tag, key.value) in seen:
            raise YamlError(f"duplicate key {key.value!r} on line {line} (first on line {seen[key.tag, key.value]})")
        seen[key.tag, key.value] = line


def load_yaml(text: str) -> Any:
    """Parse one YAML document with the limits of this module (safe types only).

    Raises YamlError (one line) for a text that is too long, too deep, recursive, too
    large once expanded, or not YAML."""
    if len(text) > MAX_BYTES:
        raise YamlError(f"longer than {MAX_BYTES:,} characters")
    try:
        _check_depth(text)
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            expanded_size(node)
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except YamlError:
        raise
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        what = err.problem or err.context or _first_line(err)
        raise YamlError(f"unreadable YAML{where}: {what}") from None
    except yaml.YAMLError as err:
        raise YamlError(f"unreadable YAML ({_first_line(err)})") from None
    except (ValueError, TypeError, OverflowError) as err:  # a tagged or typed value that does not convert
        raise YamlError(f"a value cannot be converted ({type(err).__name__}: {_first_line(err)})") from None
    except (RecursionError, MemoryError) as err:  # a limit above should have caught it first
        raise YamlError(f"too large to read ({type(err).__name__})") from None


#: the folders of configs/ by purpose (paper presets, studies, examples)
CONFIG_FOLDERS = ("paper", "studies", "examples")


def moved_preset(path: str | Path) -> Path:
    """``path``, or, for a missing ``configs/NAME.yaml`` of the flat layout of 0.1, the file's
    new place ``configs/{paper,studies,examples}/NAME.yaml``, with a one-line note on
    stderr naming it (the old names keep working for one release)."""
    path = Path(path)
    if path.exists() or path.parent.name != "configs":
        return path
    for folder in CONFIG_FOLDERS:
        moved = path.parent / folder / path.name
        if moved.is_file():
            import sys

            print(f"organoid: note: {path} has moved to {moved}; the old name goes in the next release",
                  file=sys.stderr)
            return moved
    return path

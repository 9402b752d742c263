"""A small PDDL s-expression reader that keeps character positions, for error messages that point.

PDDL is case-insensitive: symbols are lower-cased, positions refer to the original text. ``;`` starts a
comment that runs to the end of the line. Callers turn ``SExprError`` into their own error type
(``GoalParseError`` for goals, ``DomainError`` for domains).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

NAME = re.compile(r"[a-z][a-z0-9_\-]*\Z")  # a PDDL name after lower-casing


class SExprError(ValueError):
    """Malformed s-expression: ``position`` is the 0-based offset where ``expected`` should have been."""

    def __init__(self, message: str, position: int, expected: str) -> None:
        super().__init__(f"{message} at position {position}: expected {expected}")
        self.message = message
        self.position = position
        self.expected = expected


@dataclass(frozen=True)
class Symbol:
    value: str  # lower-cased
    pos: int  # offset of the first character
    end: int  # offset after the last character


@dataclass(frozen=True)
class SList:
    items: tuple[Node, ...]
    pos: int  # offset of "("
    end: int  # offset after ")"

    @property
    def close(self) -> int:
        """Offset of the closing parenthesis."""
        return self.end - 1

    def head(self) -> str | None:
        """The first item's value when it is a symbol (``"and"``, ``":action"``, a predicate name)."""
        if self.items and isinstance(self.items[0], Symbol):
            return self.items[0].value
        return None


Node = Symbol | SList


def is_name(value: str) -> bool:
    return NAME.match(value) is not None


def is_variable(value: str) -> bool:
    return value.startswith("?") and is_name(value[1:])


def read_one(text: str, what: str = "formula") -> SList:
    """Exactly one parenthesised list spanning ``text`` (comments and whitespace around are fine)."""
    reader = _Reader(text)
    start = reader.skip_blank()
    if start >= len(text):
        raise SExprError(f"empty {what}", start, "'('")
    if text[start] != "(":
        raise SExprError(f"a {what} starts with '('", start, "'('")
    node = reader.read()
    assert isinstance(node, SList)  # guaranteed: text[start] == "("
    rest = reader.skip_blank()
    if rest < len(text):
        raise SExprError(f"text after the end of the {what}", rest, f"end of the {what}")
    return node


class _Reader:
    def __init__(self, text: str) -> None:
        self.text = text
        self.i = 0

    def skip_blank(self) -> int:
        text, i = self.text, self.i
        while i < len(text):
            if text[i].isspace():
                i += 1
            elif text[i] == ";":
                newline = text.find("\n", i)
                i = len(text) if newline < 0 else newline + 1
            else:
                break
        self.i = i
        return i

    def read(self) -> Node:
        """The node starting at the next non-blank character (the caller checked there is one)."""
        start = self.skip_blank()
        text = self.text
        if text[start] == ")":
            raise SExprError("unbalanced ')'", start, "a symbol or '('")
        if text[start] != "(":
            end = start
            while end < len(text) and not text[end].isspace() and text[end] not in "();":
                end += 1
            self.i = end
            return Symbol(text[start:end].lower(), start, end)
        self.i = start + 1
        items: list[Node] = []
        while True:
            i = self.skip_blank()
            if i >= len(text):
                raise SExprError(f"the '(' at position {start} is never closed", len(text), "')'")
            if text[i] == ")":
                self.i = i + 1
                return SList(tuple(items), start, i + 1)
            items.append(self.read())


def typed_list(items: tuple[Node, ...], close: int, *, variables: bool) -> list[tuple[str, str, int]]:
    """``a b - t c`` -> ``[(a, t, pos), (b, t, pos), (c, object, pos)]``; variables when ``variables``.

    ``close`` is the offset of the list's ``)``, where a missing type name should have been.
    """
    kind = "a variable (?name)" if variables else "a name"
    out: list[tuple[str, str, int]] = []
    pending: list[tuple[str, int]] = []
    i = 0
    while i < len(items):
        node = items[i]
        if isinstance(node, SList):
            raise SExprError("a parenthesised list inside a typed list (either-types are not supported)",
                             node.pos, f"{kind} or '-'")
        if node.value == "-":
            if not pending:
                raise SExprError("'-' with nothing before it to type", node.pos, kind)
            if i + 1 >= len(items):
                raise SExprError("'-' without a type after it", close, "a type name")
            type_node = items[i + 1]
            if isinstance(type_node, SList):
                raise SExprError("either-types are not supported", type_node.pos, "a type name")
            if not is_name(type_node.value):
                raise SExprError(f"{type_node.value!r} is not a type name", type_node.pos, "a type name")
            out.extend((name, type_node.value, pos) for name, pos in pending)
            pending = []
            i += 2
            continue
        if not (is_variable(node.value) if variables else is_name(node.value)):
            what = "variable" if variables else "name"
            raise SExprError(f"{node.value!r} is not a {what}", node.pos, f"{kind} or '-'")
        pending.append((node.value, node.pos))
        i += 1
    out.extend((name, "object", pos) for name, pos in pending)
    return out

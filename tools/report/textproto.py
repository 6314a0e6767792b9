"""A reader for the Protobuf text format of the run configs (idl/config.proto), enough for the resolved
config.textproto that the learner writes: scalar fields, nested messages, [a, b] lists, strings, enums and
# comments. Python has no protobuf module on this machine (python3-protobuf is not installed), so the report
and the experiment runner read the few fields they need through this.

parse(text) returns a Message: a dict from field name to the list of its values in file order (a repeated
field has several), where a value is an int, a float, a str (strings and enum names) or a nested Message.
"""

import re

_TOKEN = re.compile(
    r'\s+|#[^\n]*'                                        # blanks and comments
    r'|(?P<str>"(?:[^"\\]|\\.)*"|\'(?:[^\'\\]|\\.)*\')'  # "..." or '...'
    r'|(?P<punct>[{}\[\]:,;<>])'
    r'|(?P<word>[^\s{}\[\]:,;<>"\'#]+)')                     # names, numbers, enums


class TextprotoError(ValueError):
    pass


class Message(dict):
    """Field name -> list of values. get() gives the first value or a default."""

    def first(self, name, default=None):
        values = self.get(name)
        return values[0] if values else default

    def path(self, dotted, default=None):
        """The first value at a dotted path, e.g. "learner.algorithm"."""
        node = self
        parts = dotted.split(".")
        for part in parts[:-1]:
            node = node.first(part)
            if not isinstance(node, Message):
                return default
        return node.first(parts[-1], default)


def _tokens(text):
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            raise TextprotoError(f"unexpected character {text[pos]!r} at offset {pos}")
        pos = m.end()
        if m.group("str") is not None:
            body = m.group("str")[1:-1]
            # Escapes (\" \n \\) only; a string without a backslash keeps its UTF-8 as it is.
            yield ("str", body.encode("utf-8").decode("unicode_escape") if "\\" in body else body)
        elif m.group("punct") is not None:
            yield ("punct", m.group("punct"))
        elif m.group("word") is not None:
            yield ("word", m.group("word"))


def _scalar(kind, token):
    if kind == "str":
        return token
    for convert in (int, float):
        try:
            return convert(token)
        except ValueError:
            pass
    if token in ("true", "True"):
        return True
    if token in ("false", "False"):
        return False
    return token  # an enum name


def parse(text):
    tokens = list(_tokens(text))
    pos = 0

    def peek():
        return tokens[pos] if pos < len(tokens) else (None, None)

    def take():
        nonlocal pos
        if pos >= len(tokens):
            raise TextprotoError("unexpected end of input")
        pos += 1
        return tokens[pos - 1]

    def message(closing):
        msg = Message()
        while True:
            kind, tok = peek()
            if kind is None:
                if closing is None:
                    return msg
                raise TextprotoError(f"missing '{closing}'")
            if kind == "punct" and tok == closing:
                take()
                return msg
            if kind == "punct" and tok in ",;":
                take()
                continue
            if kind != "word":
                raise TextprotoError(f"expected a field name, got {tok!r}")
            name = take()[1]
            kind, tok = peek()
            if kind == "punct" and tok == ":":
                take()
                kind, tok = peek()
            if kind == "punct" and tok in "{<":
                take()
                msg.setdefault(name, []).append(message("}" if tok == "{" else ">"))
            elif kind == "punct" and tok == "[":
                take()
                values = msg.setdefault(name, [])
                while True:
                    kind, tok = take()
                    if kind == "punct" and tok == "]":
                        break
                    if kind == "punct" and tok == ",":
                        continue
                    values.append(_scalar(kind, tok))
            elif kind in ("word", "str"):
                take()
                msg.setdefault(name, []).append(_scalar(kind, tok))
            else:
                raise TextprotoError(f"field '{name}' has no value")

    return message(None)


def parse_file(path):
    with open(path, encoding="utf-8") as f:
        return parse(f.read())

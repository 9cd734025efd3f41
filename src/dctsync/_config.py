"""What every validated file (a transmission, a study) shares: one error listing every problem.

Each problem is ``(path, message)``: the field's path in the file (``gears.3.face_width_mm``) and
what is wrong with it, printed one per line as ``gears.3.face_width_mm = -3.0: must be between 3
and 100 mm``. Values echoed in a message are cut to :data:`ECHO_CHARS` characters and a message to
:data:`MESSAGE_CHARS`, so that a file full of junk still gives short lines.

Numbers carry a plausible range (:func:`quantity`): the loader refuses a value outside it naming
the range and the unit, and the JSON Schema documents both.
"""

from __future__ import annotations

import math
import os
import re
import stat
import tomllib
from pathlib import Path

from pydantic import Field, ValidationError
from pydantic_core import PydanticUndefined

#: Longest echo of a value a user gave, and longest message of one problem [characters].
ECHO_CHARS = 60
MESSAGE_CHARS = 390
#: Largest file read as TOML [bytes]: a transmission or study is a few kB.
MAX_FILE_BYTES = 10 * 1024 * 1024
#: Deepest nesting of tables and arrays a file may have (a transmission has 4 levels).
MAX_DEPTH = 32
#: Where a plausible range comes from when no publication is named.
ASSUMED = "plausibility, assumed"


def echo(value, limit: int = ECHO_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters (a 100,000-character value is not echoed whole)."""
    text = repr(value) if not isinstance(value, float) else f"{value:g}" if math.isfinite(value) else repr(value)
    if len(text) <= limit:
        return text
    suffix = f"... ({len(text)} chars)"
    return text[:max(limit - len(suffix), 1)] + suffix


def echo_path(path, limit: int = 2 * ECHO_CHARS) -> str:
    """A quoted path cut at its start when long, so that the file name stays: ``'...runs/study.toml'``."""
    text = str(path)
    return repr(text) if len(text) <= limit else repr("..." + text[-(limit - 3):])


def quantity(low, high, unit: str, what: str, source: str = ASSUMED, *, default=PydanticUndefined,
             low_open: bool = False, high_open: bool = False):
    """A pydantic ``Field`` for a number with a unit and a plausible range ``[low, high]``.

    ``low_open``/``high_open`` exclude an end (a friction coefficient above 0). The range and the unit
    go into the schema (``minimum``, ``maximum``, ``unit``) and into the description; the check itself
    is :func:`range_problem`, run by every section's validator.
    """
    unit_text = f" {unit}" if unit else ""
    ends = ("(" if low_open else "[") + f"{low:g}, {high:g}" + (")" if high_open else "]")
    extra = {"unit": unit or "1", "plausible_range": [low, high], "range_source": source,
             "exclusiveMinimum" if low_open else "minimum": low, "exclusiveMaximum" if high_open else "maximum": high}
    title = f"{what} [{unit}]" if unit else what
    description = f"{what}{f' [{unit}]' if unit else ' (dimensionless)'}; plausible {ends}{unit_text} ({source})."
    return Field(default, title=title, description=description, json_schema_extra=extra)


def range_text(extra: dict) -> str:
    """``between 20 and 250 mm`` (or with open ends ``greater than 0 and at most 0.5``)."""
    low, high = extra["plausible_range"]
    unit = "" if extra["unit"] == "1" else f" {extra['unit']}"
    if "exclusiveMinimum" not in extra and "exclusiveMaximum" not in extra:
        return f"between {low:g} and {high:g}{unit}"
    lower = f"greater than {low:g}" if "exclusiveMinimum" in extra else f"at least {low:g}"
    upper = f"less than {high:g}" if "exclusiveMaximum" in extra else f"at most {high:g}"
    return f"{lower} and {upper}{unit}"


def range_problem(value, extra: dict) -> str | None:
    """The message for a number outside the plausible range of a :func:`quantity` field, else None."""
    low, high = extra["plausible_range"]
    above_low = value > low if "exclusiveMinimum" in extra else value >= low
    below_high = value < high if "exclusiveMaximum" in extra else value <= high
    if above_low and below_high:
        return None
    return f"must be {range_text(extra)}{range_note(extra)}"


def range_note(extra: dict) -> str:
    """`` (plausibility, assumed)`` after a range no publication gives, else nothing."""
    return f" ({ASSUMED})" if extra.get("range_source", "") == ASSUMED else ""


#: Characters no text in a file may hold: C0 controls but tab and newline (a terminal escape starts
#: with ESC), and DEL. Names (at most NAME_CHARS characters) may not break lines either.
_CONTROL = {chr(code) for code in range(32) if chr(code) not in "\t\n"} | {"\x7f"}
NAME_CHARS = 200


def checked_value(field, value):
    """``value`` of a pydantic field if it is plausible, else ``ValueError`` saying what is allowed.

    Numbers must be finite and inside the field's :func:`quantity` range (every item of a list);
    text must hold no control characters, and a name no line break either.
    """
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    kind = type(value)
    if kind is float or kind is int:  # one number, what most fields hold: the checks below, without the loop
        if kind is float and not math.isfinite(value):
            allowed = f" {range_text(extra)}{range_note(extra)}" if "plausible_range" in extra else ""
            raise ValueError(f"must be a finite number{allowed}")
        problem = range_problem(value, extra) if "plausible_range" in extra else None
        if problem:
            raise ValueError(problem)
        return value
    several = isinstance(value, (list, tuple, dict))
    items = value.items() if isinstance(value, dict) else enumerate(value if several else [value])
    for index, item in items:
        if isinstance(item, str):
            is_name = any(getattr(rule, "max_length", None) == NAME_CHARS for rule in field.metadata)
            bad = set(item) & (_CONTROL | ({"\n"} if is_name else set()))
            if bad:
                raise ValueError(f"{_item(several, index, item)}must not hold control characters"
                                 f"{' or line breaks' if is_name else ''} (found {echo(min(bad))})")
            continue
        if not isinstance(item, (int, float)) or isinstance(item, bool):
            continue
        if isinstance(item, float) and not math.isfinite(item):
            allowed = f" {range_text(extra)}{range_note(extra)}" if "plausible_range" in extra else ""
            raise ValueError(f"{_item(several, index, item)}must be a finite number{allowed}")
        problem = range_problem(item, extra) if "plausible_range" in extra else None
        if problem:
            raise ValueError(_item(several, index, item) + problem)
    return value


def _item(several: bool, index, item) -> str:
    """``item 2 = 0.5: `` before a message about one item of a list or table (written only for a refusal)."""
    return f"item {index} = {echo(item)}: " if several else ""


class ConfigError(ValueError):
    """A file (or a request against it) that cannot be used; ``problems`` lists ``(path, message)``."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(problem_line(path, message) for path, message in self.problems))


def problem_line(path: str, message: str) -> str:
    """One line ``path = value: what is allowed``, at most :data:`MESSAGE_CHARS` characters."""
    message = " ".join(str(message).split())  # one line whatever a value held
    line = message if not path else f"{path} {message}" if message.startswith("= ") else f"{path}: {message}"
    return line if len(line) <= MESSAGE_CHARS else line[:MESSAGE_CHARS - 3] + "..."


def pydantic_problems(error: ValidationError) -> list[tuple[str, str]]:
    """Pydantic's errors as ``(path, message)`` in the house wording, without duplicates."""
    problems = []
    for item in error.errors():
        loc = [str(part) for part in item["loc"]]
        # Union members add their type to the location (``shifts.list[str].0``); drop them.
        loc = [part for part in loc if not any(mark in part for mark in ("[", "literal", "function"))]
        path = ".".join(loc)
        message = item["msg"].replace("Input should be", "must be").replace("Value error, ", "")
        if item["type"] == "missing":
            message = "missing; this field is required"
        elif item["type"] == "extra_forbidden":
            message = "unknown field (misspelt?)"
        elif item["type"] in ("too_short", "too_long"):  # "List should have at least 3 items after validation, not 2"
            context = item.get("ctx", {})
            bound = ("at least", context.get("min_length")) if item["type"] == "too_short" else ("at most", context.get("max_length"))
            actual = context.get("actual_length")
            message = f"has {actual} item{'' if actual == 1 else 's'}: must have {bound[0]} {bound[1]}"
        elif item["type"] == "literal_error":
            choices = re.findall(r"'([^']*)'", item.get("ctx", {}).get("expected", ""))
            message = f"= {echo(item.get('input'))}: must be one of {', '.join(choices)}"
        elif re.match(r"item [^ ]+ = ", message):  # one item of a list or table (checked_value): name it by its index or key
            index, message = message[5:].split(" ", 1)
            path = f"{path}.{index}"
        elif "input" in item and not isinstance(item["input"], (dict, list)):
            message = f"= {echo(item['input'])}: {message[0].lower() + message[1:]}"
        if (path, message) not in problems:
            problems.append((path, message))
    return problems


#: A byte-order mark some Windows editors put before UTF-8 text; TOML does not allow it, so it is dropped.
BYTE_ORDER_MARK = "\ufeff"


def read_toml(path, error_class=ConfigError, what: str = "", empty: str = "give its fields (see dctsync schema)") -> dict:
    """The tables of a TOML file; an unreadable, malformed or empty file raises ``error_class``.

    Only a regular file of at most :data:`MAX_FILE_BYTES` is read (a FIFO would block, ``/dev/zero``
    never ends), as UTF-8 (a leading byte-order mark is dropped), nested at most :data:`MAX_DEPTH`
    deep. ``what`` (``"--transmission"``) starts the message, naming where the path came from.
    A file without a single field (0 bytes, or only comments) is refused, ``empty`` saying what it
    should hold: every file kind has either required fields or no use without any.
    """
    path = Path(path)
    name = f"{what} = {echo_path(path)}" if what else echo_path(path)
    text = read_text_file(path, error_class, name, MAX_FILE_BYTES).removeprefix(BYTE_ORDER_MARK)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise error_class([("", f"{name}: not valid TOML ({echo(str(error), 120)[1:-1]})")]) from None
    except RecursionError:
        raise error_class([("", f"{name}: tables or arrays nested too deeply to read (at most {MAX_DEPTH} levels)")]) from None
    if _depth(data) > MAX_DEPTH:
        raise error_class([("", f"{name}: tables or arrays nested more than {MAX_DEPTH} levels deep")])
    if not data:
        held = "0 bytes" if not text else "no field, only blank lines or comments"
        raise error_class([("", f"{name}: is empty ({held}); {empty}")])
    return data


def check_regular_file(path: Path, error_class, name: str, max_bytes: int, limit_note: str = "a file may have") -> None:
    """Refuse (one ``error_class`` problem) a path that cannot be read, is no regular file or holds more than
    ``max_bytes``; ``limit_note`` follows the size limit in the message (what a user can do about it)."""
    try:
        info = os.stat(path)
    except OSError as error:
        raise error_class([("", f"{name}: cannot be read ({error.strerror})")]) from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file (a pipe or a device)"
        raise error_class([("", f"{name}: is {kind}; give a file")])
    if info.st_size > max_bytes:
        raise error_class([("", f"{name}: {info.st_size / 1e6:.1f} MB, larger than the {max_bytes / 1e6:.0f} MB {limit_note}")])


def read_text_file(path: Path, error_class, name: str, max_bytes: int, limit_note: str = "a file may have") -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes``, else one ``error_class`` problem."""
    check_regular_file(path, error_class, name, max_bytes, limit_note)
    try:
        # O_NONBLOCK: a path swapped for a FIFO after the check must not block the open
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(descriptor, "rb") as stream:
            raw = stream.read(max_bytes + 1)
    except OSError as error:
        raise error_class([("", f"{name}: cannot be read ({error.strerror})")]) from None
    if len(raw) > max_bytes:
        raise error_class([("", f"{name}: larger than the {max_bytes / 1e6:.0f} MB a file may have")])
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        line = raw[:error.start].count(b"\n") + 1
        raise error_class([("", f"{name}: not UTF-8 text (byte 0x{raw[error.start]:02x} on line {line})")]) from None


def _depth(data) -> int:
    """Nesting depth of parsed TOML, without recursion."""
    deepest, stack = 0, [(data, 0)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth > MAX_DEPTH:
            break
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        stack.extend((child, depth + 1) for child in children if isinstance(child, (dict, list)))
    return deepest

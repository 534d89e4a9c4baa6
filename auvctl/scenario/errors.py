"""Errors of the scenario layer, and turning Pydantic's errors into one clear paragraph."""

from __future__ import annotations

import difflib
import json
import re
from pathlib import Path

from pydantic import BaseModel, ValidationError


class ScenarioError(ValueError):
    """Bad input. ``str()`` is one paragraph naming the file, the field and what is allowed."""

    exit_code = 2

    def __init__(self, message: str, file: str | Path | None = None, field: str | None = None, line: int | None = None):
        self.file = str(file) if file is not None else None
        self.field = field
        self.line = line
        self.detail = message
        where = []
        if self.file:
            where.append(self.file + (f":{line}" if line else ""))
        if field:
            where.append(f"field `{field}`")
        super().__init__((", ".join(where) + ": " if where else "") + message)


class FieldError(ValueError):
    """Raised inside a model validator to blame a named field (dotted) rather than the model."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field
        self.message = message


class NestedValidationError(ValueError):
    """A validation error of a nested model (controller gains) raised inside a validator."""

    def __init__(self, prefix: tuple, error: ValidationError):
        super().__init__(str(error))
        self.prefix = prefix
        self.error = error


def _dotted(loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = str(part)
            if not re.fullmatch(r"[A-Za-z0-9_\-]+", text):
                text = json.dumps(text)  # a key with spaces, dots or control characters, quoted as TOML would
            out += ("." if out else "") + text
    return out


def _flatten(error: ValidationError, prefix: tuple = ()) -> list[dict]:
    items = []
    for err in error.errors(include_url=False):
        inner = (err.get("ctx") or {}).get("error")
        if isinstance(inner, NestedValidationError):
            items.extend(_flatten(inner.error, prefix + tuple(err["loc"]) + inner.prefix))
        elif isinstance(inner, FieldError):
            loc = prefix + tuple(err["loc"]) + tuple(inner.field.split("."))
            items.append({**err, "loc": loc, "msg": inner.message, "type": "field_error"})
        else:
            items.append({**err, "loc": prefix + tuple(err["loc"])})
    return items


def _clean_loc(loc: tuple) -> tuple:
    # Pydantic puts the union member's tag in the path ("reference.x.sine.amplitude"): drop it.
    from auvctl.scenario.signals import SIGNAL_KINDS

    out = []
    for i, part in enumerate(loc):
        if part in SIGNAL_KINDS and i > 0 and isinstance(loc[i - 1], str):
            continue
        if part == "[key]":
            continue
        out.append(part)
    return tuple(out)


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """Field names valid at ``loc`` (best effort, for "did you mean")."""
    current: type[BaseModel] | None = model
    for part in loc:
        if current is None:
            return []
        info = current.model_fields.get(str(part))
        ann = getattr(info, "annotation", None)
        current = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return list(current.model_fields) if current else []


def locate(text: str, loc: tuple) -> int | None:
    """Best-effort line number of the TOML key at ``loc`` (tables, dotted keys, inline tables).

    Returns the line of the longest prefix of ``loc`` that appears as a table header or key.
    """
    import re

    keys = [str(p) for p in loc if not isinstance(p, int)]
    best, best_len = None, 0
    table: list[str] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        header = re.match(r"^\[\[?\s*([^\]]+?)\s*\]\]?$", line)
        if header:
            table = [k.strip().strip('"') for k in header.group(1).split(".")]
            full = table
        else:
            m = re.match(r'^([A-Za-z0-9_."\- ]+?)\s*=', line)
            if not m:
                continue
            full = table + [k.strip().strip('"') for k in m.group(1).split(".")]
        n = 0
        while n < min(len(full), len(keys)) and full[n] == keys[n]:
            n += 1
        if n == len(full) and n > best_len:
            best, best_len = lineno, n
            if n == len(keys):
                break
    return best


def describe(
    error: ValidationError,
    file: str | Path | None,
    model: type[BaseModel] | None = None,
    text: str | None = None,
    vehicle_file: str | Path | None = None,
    vehicle_text: str | None = None,
    prefix: tuple = (),
) -> ScenarioError:
    """One paragraph for a Pydantic error: file, field (and line), what is wrong and what is allowed.

    ``text`` is the file's TOML source, for line numbers. Errors in a vehicle that came from a
    vehicle file name that file and the coefficient. ``model`` is the model that was validated;
    ``prefix`` is where it sits in the file (``("controllers", "hsmc")`` for a controller's gains).
    """
    items = [{**err, "loc": tuple(prefix) + tuple(err["loc"])} for err in _flatten(error)]
    n_prefix = len(prefix)
    parts = []
    first_field = None
    first_line = None
    for err in items[:5]:
        loc = _clean_loc(err["loc"])
        field = _dotted(loc)
        first_field = first_field or field
        where = ""
        if vehicle_file and loc and loc[0] == "vehicle" and len(loc) > 1:
            line = locate(vehicle_text, loc[1:]) if vehicle_text else None
            where = f" (in {vehicle_file}" + (f", line {line})" if line else ")")
        elif text:
            line = locate(text, loc)
            if line:
                where = f" (line {line})"
                first_line = first_line or line
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if err["type"] == "extra_forbidden":
            allowed = _allowed_keys(model, loc[n_prefix:-1]) if model else []
            near = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
            msg = "unknown key" + (f" (did you mean `{near[0]}`?)" if near else "")
            if allowed:
                msg += f"; allowed here: {', '.join(allowed)}"
        elif err["type"] in ("finite_number",):
            msg = "must be a finite number (NaN and inf are not allowed)"
        elif err["type"] == "union_tag_invalid":
            from auvctl.scenario.signals import SIGNAL_KINDS

            msg = f"unknown signal kind; allowed: {', '.join(SIGNAL_KINDS)}"
        elif err["type"] == "union_tag_not_found":
            msg = "a signal needs `kind` (constant, step, ramp, sine, cosine or sum) or a plain number"
        elif err["type"] == "literal_error" and "[key]" in err["loc"]:
            msg = f"unknown name `{loc[-1]}`; " + msg.replace("Input should be", "allowed:")
        inp = err.get("input")
        if (
            err["type"] not in ("missing", "extra_forbidden", "field_error")
            and not (err["type"] == "literal_error" and "[key]" in err["loc"])
            and not isinstance(inp, (dict, list))
        ):
            msg += f" (got {inp!r})"
        parts.append(f"`{field}`{where}: {msg}" if field else msg)
    more = f" (and {len(items) - 5} more)" if len(items) > 5 else ""
    where = f"{file}: " if file else ""
    message = (where + "; ".join(parts) + more + ".").replace("\n", " ")
    err = ScenarioError(message, None, None)
    err.file, err.field, err.line = (str(file) if file else None), first_field, first_line
    return err

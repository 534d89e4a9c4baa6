"""The suite file of ``auvctl league`` (TOML, validated by pydantic; docs/league.md, "The suite").

A suite names its ``controllers``, ``scenarios``, the tuning budget ``trials`` (the same for every
controller: that is the point of a league), the ``train_seeds`` the tuner scores candidates on and the
``eval_seeds`` the best gains are judged on (disjoint: a gain tuned on a seed is not judged on it),
``[vary]`` (the parameters drawn per seed, ``auvctl sweep --vary``'s syntax) and the ``objective``
(``auvctl tune``'s, default ``tracking=1``). Shipped suites live in ``scenarios/suites/`` (package data
``auvctl.scenarios``); a path to a ``.toml`` file works too.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from auvctl.scenario.errors import ScenarioError, describe


class Suite(BaseModel):
    """A league's suite (see the module docstring; each field's ``description`` says what it holds)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(..., min_length=1, pattern=r"^[A-Za-z0-9_.-]+$", description="the suite's name")
    description: str = Field("", description="one line on what the suite compares")
    controllers: list[str] = Field(..., min_length=1, description="controller names (auvctl controllers)")
    scenarios: list[str] = Field(..., min_length=1, description="scenario names or paths")
    trials: int = Field(..., ge=1, description="tuning trials per cell, the same for every controller")
    train_seeds: list[int] = Field(..., min_length=1, description="seeds of the draws the tuner scores on")
    eval_seeds: list[int] = Field(..., min_length=1, description="seeds of the draws the best gains are judged on")
    vary: dict[str, str] = Field(default_factory=dict, description="path -> spread (10% or 0.5), drawn per seed")
    objective: str = Field("tracking=1", description="the tuning objective, tune's --objective")
    batch: int = Field(8, ge=1, description="trials asked and scored together (tune's --batch)")
    overrides: list[str] = Field(default_factory=list, description="--set assignments for every scenario")

    @field_validator("controllers", "scenarios", "train_seeds", "eval_seeds")
    @classmethod
    def _once(cls, v: list[Any]) -> list[Any]:
        """Each item once."""
        twice = sorted({str(x) for x in v if v.count(x) > 1})
        if twice:
            raise ValueError(f"{', '.join(twice)} given more than once")
        return v

    @field_validator("train_seeds", "eval_seeds")
    @classmethod
    def _non_negative(cls, v: list[int]) -> list[int]:
        """Seeds are numpy seeds: >= 0."""
        if any(s < 0 for s in v):
            raise ValueError("seeds must be integers >= 0")
        return v

    @model_validator(mode="after")
    def _disjoint(self) -> Suite:
        """Training and evaluation seeds share none."""
        both = sorted(set(self.train_seeds) & set(self.eval_seeds))
        if both:
            raise ValueError(
                f"train_seeds and eval_seeds share {', '.join(map(str, both))}: gains tuned on a seed would be judged "
                "on it, so the evaluation would not be held out; give disjoint seeds"
            )
        return self

    def vary_options(self) -> list[str]:
        """``[vary]`` as ``--vary`` options (``PATH=SPREAD``), in the file's order."""
        return [f"{p}={s}" for p, s in self.vary.items()]


class SuiteError(ScenarioError):
    """A suite file that does not load or validate (exit 2)."""


def suites_dir() -> Path:
    """The directory of the shipped suites (``suites/`` of the package data ``auvctl.scenarios``)."""
    from auvctl.scenario.library import package_dir

    return package_dir() / "suites"


def available() -> dict[str, Path]:
    """Shipped suite name -> its file."""
    d = suites_dir()
    return {p.stem: p for p in sorted(d.glob("*.toml"))} if d.is_dir() else {}


def find(name_or_path: str) -> Path:
    """The suite file of a shipped name or a path; SuiteError for no such suite (with the nearest name) or file."""
    known = available()
    if name_or_path in known:
        return known[name_or_path]
    path = Path(name_or_path)
    if name_or_path.endswith(".toml") or path.is_file():
        if not path.is_file():
            raise SuiteError(f"{path}: no such suite file", file=path)
        return path
    near = difflib.get_close_matches(name_or_path, list(known), n=1)
    hint = f" (did you mean `{near[0]}`?)" if near else ""
    raise SuiteError(
        f"no suite named `{name_or_path}`{hint}; shipped: {', '.join(known) or 'none'} (in {suites_dir()}); "
        "a path to a .toml file works too"
    )


def load_suite(name_or_path: str, overrides: dict[str, Any] | None = None) -> tuple[Suite, Path]:
    """Read and validate a suite (a shipped name or a path); returns it and its file.

    ``overrides`` replace top-level fields before validation (the tests' shorter suites). SuiteError
    for no such suite, a file that is not TOML, or a field that does not validate (the field, its
    line, what is allowed, the nearest key for an unknown one).
    """
    path = find(name_or_path)
    text = path.read_text(encoding="utf-8")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: not a valid TOML file: {exc}", file=path) from None
    doc.update(overrides or {})
    try:
        return Suite.model_validate(doc), path
    except ValidationError as exc:
        err = describe(exc, path, Suite, text)
        raise SuiteError(err.detail, file=path, field=err.field, line=err.line) from None


__all__ = ["Suite", "SuiteError", "available", "find", "load_suite", "suites_dir"]

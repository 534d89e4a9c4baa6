"""Typed time signals for references, disturbances and open-loop forces.

A signal is data, never code: one of a few kinds, each with named parameters, and sums of them.
Each evaluates itself and its first and second time derivatives analytically, vectorised over an
array of times. In TOML::

    [reference.x]
    kind = "sine"          # 3 sin(0.01 t), case 1 of the paper
    amplitude = 3.0
    omega = 0.01

    [reference.z]
    kind = "sum"
    terms = [{kind = "constant", value = -10.0}, {kind = "ramp", slope = 0.1, start = 5.0}]

A bare number stands for ``{kind = "constant", value = number}``.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


class _Signal(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    def evaluate(self, t: np.ndarray, order: int = 0) -> np.ndarray:
        """The signal's ``order``-th time derivative (0, 1 or 2) at the times ``t``."""
        raise NotImplementedError

    def is_constant(self) -> bool:
        return False


class Constant(_Signal):
    """y = value."""

    kind: Literal["constant"] = "constant"
    value: FiniteFloat = 0.0

    def evaluate(self, t, order=0):
        t = np.asarray(t, dtype=float)
        return np.full_like(t, self.value if order == 0 else 0.0)

    def is_constant(self) -> bool:
        return True


class Step(_Signal):
    """y = initial for t < time, final for t >= time. Its derivatives are taken as 0 (the
    impulse at ``time`` is not representable; a controller sees the jump in the error)."""

    kind: Literal["step"] = "step"
    time: FiniteFloat = 0.0
    initial: FiniteFloat = 0.0
    final: FiniteFloat = 1.0

    def evaluate(self, t, order=0):
        t = np.asarray(t, dtype=float)
        if order:
            return np.zeros_like(t)
        return np.where(t < self.time, self.initial, self.final)


class Ramp(_Signal):
    """y = offset + slope * max(t - start, 0)."""

    kind: Literal["ramp"] = "ramp"
    slope: FiniteFloat = 1.0
    start: FiniteFloat = 0.0
    offset: FiniteFloat = 0.0

    def evaluate(self, t, order=0):
        t = np.asarray(t, dtype=float)
        if order == 0:
            return self.offset + self.slope * np.maximum(t - self.start, 0.0)
        if order == 1:
            return np.where(t >= self.start, self.slope, 0.0)
        return np.zeros_like(t)


class Sine(_Signal):
    """y = offset + amplitude * sin(omega t + phase)   (omega in rad/s, phase in rad)."""

    kind: Literal["sine"] = "sine"
    amplitude: FiniteFloat = 1.0
    omega: FiniteFloat = 1.0
    phase: FiniteFloat = 0.0
    offset: FiniteFloat = 0.0

    def _shift(self) -> float:
        return 0.0

    def evaluate(self, t, order=0):
        t = np.asarray(t, dtype=float)
        a, w = self.amplitude, self.omega
        # d^n/dt^n sin(wt + p) = w^n sin(wt + p + n pi/2)
        y = a * w**order * np.sin(w * t + self.phase + self._shift() + order * np.pi / 2)
        return y + self.offset if order == 0 else y

    def is_constant(self) -> bool:
        return self.amplitude == 0.0 or self.omega == 0.0


class Cosine(Sine):
    """y = offset + amplitude * cos(omega t + phase)."""

    kind: Literal["cosine"] = "cosine"

    def _shift(self) -> float:
        return np.pi / 2  # cos(x) = sin(x + pi/2)


class Sum(_Signal):
    """y = sum of the terms (each any signal kind, sums included)."""

    kind: Literal["sum"] = "sum"
    terms: list[Signal] = Field(default_factory=list)

    def evaluate(self, t, order=0):
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for term in self.terms:
            out = out + term.evaluate(t, order)
        return out

    def is_constant(self) -> bool:
        return all(term.is_constant() for term in self.terms)


def _number_is_constant(value):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return {"kind": "constant", "value": value}
    return value


Signal = Annotated[
    Constant | Step | Ramp | Sine | Cosine | Sum,
    Field(discriminator="kind"),
    BeforeValidator(_number_is_constant),
]
Sum.model_rebuild()

SIGNAL_KINDS = ("constant", "step", "ramp", "sine", "cosine", "sum")

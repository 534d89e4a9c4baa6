"""Vectors of the four DOFs and 4 x 4 matrices as named tuples, with numpy-like operators.

The model's equations act on 4-vectors (eta, nu, tau) and 4 x 4 matrices (M, C(nu), D(nu),
J(psi)). Written with numpy arrays, every ``a + b`` allocates memory, which costs about 40 ns
in compiled code: more than the arithmetic. Written with :class:`Vec4` and :class:`Mat4`,
the same expressions stay in registers, so the physics can be written once, as it reads in
the paper, and run compiled::

    nu_dot = M_inv @ (tau - C @ nu - D @ nu)        # Eq. (1), second line

Operators (the same in plain Python and in numba-compiled code, which is what makes the
debugging path, ``NUMBA_DISABLE_JIT=1``, run the very same functions):

- ``v + w``, ``v - w``, ``v * w``, ``v / w``: element-wise, also with a scalar on either side
  (``k * e`` with a per-axis gain ``k`` is the paper's ``diag(k) e``);
- ``-v``; ``A @ v`` (matrix times vector), ``A + B``, ``A.T``; :class:`Rot4` (the structure of
  J(psi)) has ``R @ v`` and ``R.T``;
- :data:`O`, a structural zero: ``Mat4(Vec4(O, -m * r, O, ...), ...)`` writes a sparse matrix
  as it is printed, and compiled code skips its zero entries;
- functions :func:`dot`, :func:`sign`, :func:`sat`, :func:`tanh`, :func:`clip`, :func:`absolute`,
  :func:`all_finite`, :func:`diag`.

Only :class:`Vec4` and :class:`Mat4` get these operators: a plain tuple keeps Python's meaning
(``+`` concatenates). Conversions from and to numpy: :func:`vec4`, :func:`mat4`,
:func:`as_array`.

Why this module is long: every operator exists twice by nature, for Python (the named tuples'
methods) and for numba (an ``@overload`` of the same operator), and the structural zero ``O``
needs its own numba type, data model and lowering; split, the two halves of one operator would
sit in different files.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numba import literal_unroll, types
from numba.core.imputils import lower_constant
from numba.extending import (
    NativeValue,
    box,
    models,
    overload,
    overload_attribute,
    register_model,
    typeof_impl,
    unbox,
)

from auvctl.jit import njit


class Zero(float):
    """A structural zero: an entry that is 0 whatever the state (most of C(nu) and D(nu)).

    It is 0.0 to numpy and to Python; in compiled code it has a type of its own, so products
    with it vanish when the code is compiled, not at every evaluation: ``C @ nu`` costs only the
    entries Eq. (4) has. Use the instance :data:`O`.
    """

    def __new__(cls, *_: Any) -> Zero:
        return float.__new__(cls, 0.0)

    def __reduce__(self) -> tuple[type, tuple]:
        return (Zero, ())

    def __repr__(self) -> str:
        return "O"


O = Zero()


class Vec4(NamedTuple):
    """One value per DOF, in the order surge, sway, heave, yaw (or x, y, z, psi).

    Attributes
    ----------
    x0, x1, x2, x3 : float
        The entries of DOF 1..4 (Table 1), in the vector's unit (m, m/s, N, ...; rad and N m
        for yaw). An entry may be the structural zero :data:`O`.
    """

    x0: float
    x1: float
    x2: float
    x3: float

    def __add__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.add, self, other)

    def __radd__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.add, other, self)

    def __sub__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.sub, self, other)

    def __rsub__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.sub, other, self)

    def __mul__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.mul, self, other)

    def __rmul__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.mul, other, self)

    def __truediv__(self, other: Any) -> Vec4:
        return _elementwise_py(operator.truediv, self, other)

    def __neg__(self) -> Vec4:
        return _neg(self)


class Mat4(NamedTuple):
    """A 4 x 4 matrix as four :class:`Vec4` rows.

    Attributes
    ----------
    r0, r1, r2, r3 : Vec4
        Rows 1..4 (entry ``[i][j]`` is row i, column j; :data:`O` where the matrix is zero
        whatever the state).
    """

    r0: Vec4
    r1: Vec4
    r2: Vec4
    r3: Vec4

    def __matmul__(self, other: Vec4) -> Vec4:
        return _matvec(self, other)

    def __add__(self, other: Any) -> Mat4:
        return _matadd(self, other)

    @property
    def T(self) -> Mat4:
        """The transpose."""
        return _transpose(self)


class Rot4(NamedTuple):
    """A rotation by an angle about z on the first two entries, the identity on the last two:
    the structure of J(psi) in Eq. (2), kept as (cos, sin) so that ``J @ v`` costs what the
    rotation costs and not a full 4 x 4 product. ``as_array`` gives the matrix.

    Attributes
    ----------
    c : float
        cos of the angle.
    s : float
        sin of the angle.
    """

    c: float
    s: float

    def __matmul__(self, other: Vec4) -> Vec4:
        return _rotate(self, other)

    @property
    def T(self) -> Rot4:
        """The transpose, which is the inverse: the rotation by minus the angle."""
        return _rot_transpose(self)


# -- the operations, written once; numba compiles the same functions ---------------------------------


def _elementwise(op: Callable[[Any, Any], Any]) -> tuple[Callable, Callable, Callable]:
    """vector-vector, vector-scalar and scalar-vector forms of an element-wise operator."""

    def vv(a, b):
        return Vec4(op(a[0], b[0]), op(a[1], b[1]), op(a[2], b[2]), op(a[3], b[3]))

    def vs(a, b):
        return Vec4(op(a[0], b), op(a[1], b), op(a[2], b), op(a[3], b))

    def sv(a, b):
        return Vec4(op(a, b[0]), op(a, b[1]), op(a, b[2]), op(a, b[3]))

    return vv, vs, sv


_FORMS = {op: _elementwise(op) for op in (operator.add, operator.sub, operator.mul, operator.truediv)}


def _elementwise_py(op: Callable[[Any, Any], Any], a: Any, b: Any) -> Vec4:
    vv, vs, sv = _FORMS[op]
    if isinstance(a, tuple):
        return vv(a, b) if isinstance(b, tuple) else vs(a, b)
    return sv(a, b)


def _neg(a):
    return Vec4(-a[0], -a[1], -a[2], -a[3])


def _matvec(A, x):
    # each row summed as (a0 x0 + a1 x1) + (a2 x2 + a3 x3), the order of :func:`dot`
    return Vec4(
        (A[0][0] * x[0] + A[0][1] * x[1]) + (A[0][2] * x[2] + A[0][3] * x[3]),
        (A[1][0] * x[0] + A[1][1] * x[1]) + (A[1][2] * x[2] + A[1][3] * x[3]),
        (A[2][0] * x[0] + A[2][1] * x[1]) + (A[2][2] * x[2] + A[2][3] * x[3]),
        (A[3][0] * x[0] + A[3][1] * x[1]) + (A[3][2] * x[2] + A[3][3] * x[3]),
    )


def _rotate(A, x):
    return Vec4(A[0] * x[0] - A[1] * x[1], A[1] * x[0] + A[0] * x[1], x[2], x[3])


def _rot_transpose(A):
    return Rot4(A[0], -A[1])


def _transpose(A):
    return Mat4(
        Vec4(A[0][0], A[1][0], A[2][0], A[3][0]),
        Vec4(A[0][1], A[1][1], A[2][1], A[3][1]),
        Vec4(A[0][2], A[1][2], A[2][2], A[3][2]),
        Vec4(A[0][3], A[1][3], A[2][3], A[3][3]),
    )


def _matadd(A, B):
    return Mat4(
        Vec4(A[0][0] + B[0][0], A[0][1] + B[0][1], A[0][2] + B[0][2], A[0][3] + B[0][3]),
        Vec4(A[1][0] + B[1][0], A[1][1] + B[1][1], A[1][2] + B[1][2], A[1][3] + B[1][3]),
        Vec4(A[2][0] + B[2][0], A[2][1] + B[2][1], A[2][2] + B[2][2], A[2][3] + B[2][3]),
        Vec4(A[3][0] + B[3][0], A[3][1] + B[3][1], A[3][2] + B[3][2], A[3][3] + B[3][3]),
    )


@njit
def _sgn(s):
    if s > 0:
        return 1.0
    if s < 0:
        return -1.0
    if s == 0:
        return 0.0
    return s  # NaN stays NaN, as numpy.sign does


@njit
def dot(a: Vec4, b: Vec4) -> float:
    """a^T b, summed as (a0 b0 + a1 b1) + (a2 b2 + a3 b3).

    Parameters
    ----------
    a, b : Vec4
        The two vectors.
    """
    return (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3])


@njit
def sign(v: Vec4) -> Vec4:
    """sgn, element-wise (sgn(0) = 0; NaN stays NaN).

    Parameters
    ----------
    v : Vec4
        The argument.
    """
    return Vec4(_sgn(v[0]), _sgn(v[1]), _sgn(v[2]), _sgn(v[3]))


@njit
def clip(v: Vec4, lo: Vec4, hi: Vec4) -> Vec4:
    """min(max(v, lo), hi), element-wise; infinite bounds leave ``v`` exactly as it is.

    Parameters
    ----------
    v : Vec4
        The value.
    lo, hi : Vec4
        Lower and upper bounds per entry (``-inf``/``inf``: none).
    """
    return Vec4(
        min(max(v[0], lo[0]), hi[0]),
        min(max(v[1], lo[1]), hi[1]),
        min(max(v[2], lo[2]), hi[2]),
        min(max(v[3], lo[3]), hi[3]),
    )


@njit
def sat(v: Vec4) -> Vec4:
    """v clipped to [-1, 1], element-wise (the boundary-layer switching function).

    Parameters
    ----------
    v : Vec4
        The argument (for the HSMC, S / phi).
    """
    return Vec4(
        min(max(v[0], -1.0), 1.0), min(max(v[1], -1.0), 1.0), min(max(v[2], -1.0), 1.0), min(max(v[3], -1.0), 1.0)
    )


@njit
def tanh(v: Vec4) -> Vec4:
    """tanh, element-wise.

    Parameters
    ----------
    v : Vec4
        The argument.
    """
    return Vec4(math.tanh(v[0]), math.tanh(v[1]), math.tanh(v[2]), math.tanh(v[3]))


@njit
def absolute(v: Vec4) -> Vec4:
    """|v|, element-wise.

    Parameters
    ----------
    v : Vec4
        The argument.
    """
    return Vec4(abs(v[0]), abs(v[1]), abs(v[2]), abs(v[3]))


@njit
def all_finite(v: Vec4) -> bool:
    """True if no element is NaN or infinite.

    Parameters
    ----------
    v : Vec4
        The vector tested.
    """
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2]) and math.isfinite(v[3])


@njit
def diag(v: Vec4) -> Mat4:
    """The diagonal matrix with ``v`` on its diagonal (structural zeros elsewhere).

    Parameters
    ----------
    v : Vec4
        The diagonal (a per-axis gain ``k`` gives the paper's diag(k)).
    """
    return Mat4(Vec4(v[0], O, O, O), Vec4(O, v[1], O, O), Vec4(O, O, v[2], O), Vec4(O, O, O, v[3]))


def store(out: np.ndarray, k: int, j: int, value: Any) -> int:
    """Write a float or a :class:`Vec4` into column ``k`` of ``out`` from row ``j`` on
    (``out[j:, k]``); return the next free row.

    The simulation loop uses it to lay a controller's diagnostics (a named tuple of floats and
    Vec4s) out as one sample's column of numbers (one row per channel).

    Parameters
    ----------
    out : numpy.ndarray
        The record, shape (channels, samples).
    k : int
        The sample (column).
    j : int
        The first row written.
    value : float or Vec4
        One row for a float, four for a Vec4.

    Returns
    -------
    int
        The row after the last one written.
    """
    if isinstance(value, tuple):
        for i in range(4):
            out[j + i, k] = value[i]
        return j + 4
    out[j, k] = value
    return j + 1


def store_all(out: np.ndarray, k: int, at: int, values: tuple) -> int:
    """Write every float and :class:`Vec4` of ``values`` into column ``k`` of ``out`` from row
    ``at`` on, in order; return the next free row.

    Parameters
    ----------
    out : numpy.ndarray
        The record, shape (channels, samples).
    k : int
        The sample (column).
    at : int
        The first row written.
    values : tuple of float and Vec4
        A law's Info, field by field (see :func:`store`).

    Returns
    -------
    int
        The row after the last one written.
    """
    j = at
    for value in values:
        j = store(out, k, j, value)
    return j


ZERO = Vec4(0.0, 0.0, 0.0, 0.0)
ONES = Vec4(1.0, 1.0, 1.0, 1.0)
INF = Vec4(math.inf, math.inf, math.inf, math.inf)


# -- conversions from and to numpy (plain Python, outside compiled code) --------------------------------


def vec4(values: Any) -> Vec4:
    """A Vec4 of floats from any sequence of four numbers.

    Parameters
    ----------
    values : array_like
        Four numbers (any shape holding exactly four).

    Raises
    ------
    ValueError
        When ``values`` does not hold four numbers.
    """
    a = np.asarray(values, dtype=float).reshape(4)
    return Vec4(float(a[0]), float(a[1]), float(a[2]), float(a[3]))


def mat4(values: Any) -> Mat4:
    """A Mat4 of floats from any 4 x 4 array-like.

    Parameters
    ----------
    values : array_like
        Sixteen numbers, row by row (any shape holding exactly sixteen).

    Raises
    ------
    ValueError
        When ``values`` does not hold sixteen numbers.
    """
    A = np.asarray(values, dtype=float).reshape(4, 4)
    return Mat4(vec4(A[0]), vec4(A[1]), vec4(A[2]), vec4(A[3]))


def as_array(value: Vec4 | Mat4 | Rot4) -> np.ndarray:
    """A numpy array (shape (4,) or (4, 4)) of a Vec4, a Mat4 or a Rot4.

    Parameters
    ----------
    value : Vec4, Mat4 or Rot4
        The value converted (a Rot4 becomes its full 4 x 4 matrix, J(psi) of Eq. 2).
    """
    if isinstance(value, Rot4):
        c, s = value
        return np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return np.array(value, dtype=float)


def width(annotation: Any) -> int:
    """Number of floats a field annotated ``float`` (1) or ``Vec4`` (4) takes in a row.

    Parameters
    ----------
    annotation : type or str
        A field's annotation in a law's Info (the type or its name).

    Raises
    ------
    TypeError
        For any other annotation.
    """
    if annotation in (float, "float"):
        return 1
    if annotation in (Vec4, "Vec4"):
        return 4
    raise TypeError(f"a diagnostic field must be float or Vec4, got {annotation!r}")


# -- numba: the structural zero's type -----------------------------------------------------------------


class ZeroType(types.Dummy):
    """numba's type of :data:`O`."""

    def __init__(self) -> None:
        super().__init__(name="Zero")


zero_type = ZeroType()


@typeof_impl.register(Zero)
def _typeof_zero(val, c):
    return zero_type


register_model(ZeroType)(models.OpaqueModel)


@lower_constant(ZeroType)
def _constant_zero(context, builder, ty, pyval):
    return context.get_dummy_value()


@unbox(ZeroType)
def _unbox_zero(typ, obj, c):
    return NativeValue(c.context.get_dummy_value())


@box(ZeroType)
def _box_zero(typ, val, c):
    return c.pyapi.float_from_double(c.context.get_constant(types.float64, 0.0))  # O is 0.0 to Python


def _is_zero(ty: Any) -> bool:
    return isinstance(ty, ZeroType)


def _is_real(ty: Any) -> bool:
    return isinstance(ty, types.Number) or _is_zero(ty)


@overload(operator.add)
def _zero_add(a, b):
    if _is_zero(a) and _is_real(b):
        return lambda a, b: b
    if _is_zero(b) and isinstance(a, types.Number):
        return lambda a, b: a
    return None


@overload(operator.sub)
def _zero_sub(a, b):
    if _is_zero(b) and _is_real(a):
        return lambda a, b: a
    if _is_zero(a) and isinstance(b, types.Number):
        return lambda a, b: -b
    return None


@overload(operator.mul)
def _zero_mul(a, b):
    if (_is_zero(a) and _is_real(b)) or (_is_zero(b) and isinstance(a, types.Number)):
        return lambda a, b: O
    return None


@overload(operator.neg)
def _zero_neg(a):
    return (lambda a: O) if _is_zero(a) else None


@overload(abs)
def _zero_abs(a):
    return (lambda a: O) if _is_zero(a) else None


@overload(float)
def _zero_float(a):
    return (lambda a: 0.0) if _is_zero(a) else None


# -- numba: operators for Vec4 and Mat4 only, and the compiled store -----------------------------------


def _is(ty: Any, cls: type) -> bool:
    # numba's two named-tuple types (BaseNamedTuple's only subclasses) are the ones with an instance_class.
    return isinstance(ty, (types.NamedTuple, types.NamedUniTuple)) and ty.instance_class is cls


def _register_elementwise(op: Callable[[Any, Any], Any]) -> None:
    vv, vs, sv = _FORMS[op]

    @overload(op)
    def _typed(a, b):
        if _is(a, Vec4) and _is(b, Vec4):
            return vv
        if _is(a, Vec4) and isinstance(b, types.Number):
            return vs
        if isinstance(a, types.Number) and _is(b, Vec4):
            return sv
        return None


for _op in _FORMS:
    _register_elementwise(_op)


@overload(operator.neg)
def _typed_neg(a):
    return _neg if _is(a, Vec4) else None


@overload(operator.matmul)
def _typed_matmul(A, x):
    if _is(x, Vec4):
        if _is(A, Mat4):
            return _matvec
        if _is(A, Rot4):
            return _rotate
    return None


@overload(operator.add)
def _typed_matadd(A, B):
    return _matadd if _is(A, Mat4) and _is(B, Mat4) else None


@overload_attribute(types.BaseNamedTuple, "T")
def _typed_transpose(A):
    if _is(A, Mat4):
        return _transpose
    if _is(A, Rot4):
        return _rot_transpose
    return None


@overload(store)
def _typed_store(out, k, j, value):
    if _is(value, Vec4):

        def store_vec(out, k, j, value):
            out[j, k] = float(value[0])
            out[j + 1, k] = float(value[1])
            out[j + 2, k] = float(value[2])
            out[j + 3, k] = float(value[3])
            return j + 4

        return store_vec
    if isinstance(value, types.Number):

        def store_number(out, k, j, value):
            out[j, k] = value
            return j + 1

        return store_number
    return None


@overload(store_all)
def _typed_store_all(out, k, at, values):
    if not isinstance(values, types.BaseTuple):
        return None
    if len(values) == 0:

        def store_nothing(out, k, at, values):
            return at

        return store_nothing

    def store_each(out, k, at, values):
        j = at
        for value in literal_unroll(values):
            j = store(out, k, j, value)
        return j

    return store_each


__all__ = [
    "INF",
    "ONES",
    "ZERO",
    "Mat4",
    "O",
    "Rot4",
    "Vec4",
    "Zero",
    "absolute",
    "all_finite",
    "as_array",
    "clip",
    "diag",
    "dot",
    "mat4",
    "sat",
    "sign",
    "store",
    "store_all",
    "tanh",
    "vec4",
    "width",
]

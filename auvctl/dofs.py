"""Names of the four degrees of freedom, in the paper's order (Table 1).

Index i is the same DOF in every vector: position/angle ``eta[i]``, body velocity ``nu[i]``
and force/moment ``tau[i]``. The ``Literal`` types are the same names as types (a scenario's
keys are validated against them); the type checker holds each tuple to its type.
"""

from typing import Literal

DofName = Literal["surge", "sway", "heave", "yaw"]
PositionName = Literal["x", "y", "z", "psi"]
VelocityName = Literal["u", "v", "w", "r"]
StateName = Literal["x", "y", "z", "psi", "u", "v", "w", "r"]

DOFS: tuple[DofName, ...] = ("surge", "sway", "heave", "yaw")  # Table 1, DOF 1..4
POSITIONS: tuple[PositionName, ...] = ("x", "y", "z", "psi")  # eta, Table 1
VELOCITIES: tuple[VelocityName, ...] = ("u", "v", "w", "r")  # nu, Table 1
STATE: tuple[StateName, ...] = POSITIONS + VELOCITIES  # x = [eta, nu]

# Name -> index, looked up with any string (a name not listed is a KeyError).
DOF_INDEX: dict[str, int] = {name: i for i, name in enumerate(DOFS)}
POSITION_INDEX: dict[str, int] = {name: i for i, name in enumerate(POSITIONS)}

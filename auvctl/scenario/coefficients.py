"""The coefficients a vehicle file may name, with their units (the paper's Table 2, dots restored).

Table 2 lost the dots over the hydrodynamic derivatives in extraction; the names here restore
them as docs/reading.md reads them by unit ("dot" marks an added mass: ``Y_vdot`` is the
paper's Y with a dot over v). Coefficients a file leaves out are 0.
"""

from __future__ import annotations

COEFFICIENTS: dict[str, str] = {
    "m": "kg",  # mass
    "x_g": "m",  # centre of gravity, body x
    "y_g": "m",  # centre of gravity, body y
    "z_g": "m",  # centre of gravity, body z (enters no 4-DOF equation; must be 0)
    "I_z": "kg m^2",  # yaw moment of inertia
    "X_udot": "kg",  # added mass, surge
    "X_wdot": "kg",  # added mass, surge-heave
    "Y_vdot": "kg",  # added mass, sway
    "Y_rdot": "kg m",  # added mass, sway-yaw
    "Z_udot": "kg",  # added mass, heave-surge
    "Z_wdot": "kg",  # added mass, heave
    "N_vdot": "kg m",  # added mass, yaw-sway
    "N_rdot": "kg m^2",  # added inertia, yaw
    "X_u": "kg/s",  # linear surge damping
    "X_uu": "kg/m",  # quadratic surge damping X_u|u|
    "Y_v": "kg/s",  # linear sway damping
    "Y_vv": "kg/m",  # quadratic sway damping Y_v|v|
    "Y_r": "kg m/s",  # sway-yaw cross damping
    "Z_w": "kg/s",  # linear heave damping
    "Z_ww": "kg/m",  # quadratic heave damping Z_w|w|
    "N_r": "kg m^2/s",  # linear yaw damping
    "N_rr": "kg m^2",  # quadratic yaw damping N_r|r|
    "Z_0": "N",  # restoring heave force (Table 2: 0; Eq. 1 has no restoring term, must be 0)
}

__all__ = ["COEFFICIENTS"]

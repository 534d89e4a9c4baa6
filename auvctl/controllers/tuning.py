"""How the tuner searches a controller's gains by default: for each gain, a range, a scale and the
reason for them (``auvctl tune`` records the reason in ``tune.json``; docs/tune.md, "The space",
repeats each). A controller declares its table as :attr:`Controller.tuning
<auvctl.controllers.base.Controller.tuning>`; a gain without an entry gets the tuner's generic
range around its scenario value, and ``--space`` overrides either.

The tables of the built-in controllers are here, one constant each, beside one another so that
their reasons can be read together; each reason names the equation or the source the range comes
from.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GainRange:
    """A gain's default search range and why.

    Parameters
    ----------
    low, high : float
        The range ``low:high``, in the gain's unit.
    log : bool
        The scale: log (True) or linear.
    reason : str
        Why this range and scale (recorded in ``tune.json``).
    axes : str, optional
        For a per-axis gain, the label group of the split it runs over (``eta1``, ``eta2``,
        ``nu1``, ``nu2`` or ``actuated``).
    needs_subsystem2 : bool, optional
        Held on a fully actuated split (the gain acts on subsystem 2 only).
    held : str, optional
        Why the gain is held unless ``--space`` names it ("": tuned by default).
    with_boundary_layer : bool, optional
        Held with ``switching = sign`` (the gain shapes a boundary layer).
    """

    low: float
    high: float
    log: bool
    reason: str
    axes: str | None = None
    needs_subsystem2: bool = False
    held: str = ""
    with_boundary_layer: bool = False


TIME_CONSTANT = (
    "time constants from 100 s (a case's horizon) down to 0.1 s (ten steps of dt = 0.01 s); three decades, so log"
)

HSMC: dict[str, GainRange] = {
    "k1": GainRange(0.01, 10.0, True, f"on S1 = 0, e1 decays as exp(-k1 t) (Eq. 22): {TIME_CONSTANT}", axes="eta1"),
    "k2": GainRange(0.01, 10.0, True, f"on S2 = 0, e3 decays as exp(-k2 t) (Eq. 22): {TIME_CONSTANT}", "eta2", True),
    "lam": GainRange(
        0.1,
        10.0,
        True,
        "a decade either side of 1",
        axes="actuated",
        held=(
            "scaling lambda_j and beta_j by c leaves tau_eq and the k S term of Eq. (26) unchanged and divides "
            "delta_j's term by c (exactly for sgn; for sat/tanh up to the boundary layer), so with beta and delta "
            "tuned, lambda adds nothing: held at the scenario's value (name it in --space to tune it)"
        ),
    ),
    "beta": GainRange(
        1e-4,
        1.0,
        True,
        "beta/lambda weighs S2 against S1 (Eq. 22): from 1e-4 (subsystem 2 all but ignored) to 1 (equal "
        "weight); G = lambda g1 + beta g2 may turn singular inside (for Table 2, at beta/lambda = 0.51), where "
        "the precondition check prunes the candidate; four decades, so log",
        "actuated",
        True,
    ),
    "k": GainRange(
        0.01,
        10.0,
        True,
        f"reaching rate of S_dot = -k S - delta sw(S) (Eq. 27): {TIME_CONSTANT} (the Field allows k = 0, "
        "which a log scale cannot hold: --space controllers.hsmc.k=0:10 for a linear range from 0)",
        "actuated",
    ),
    "delta": GainRange(
        1e-3,
        10.0,
        True,
        "switching gain of Eq. (26): it must dominate the disturbance's image G Delta in S_dot (|G Delta| <= 1.08 "
        "for case 1's Delta); from 1e-3 (no margin) to 10 (ten times case 1's need); four decades, so log",
        "actuated",
    ),
    "boundary_layer": GainRange(
        1e-3,
        1.0,
        True,
        "phi of sat(S/phi), tanh(S/phi): from 1e-3 (all but sgn) to 1 (S held only to within about phi); "
        "three decades, so log",
        with_boundary_layer=True,
    ),
}

BACKSTEPPING: dict[str, GainRange] = {
    "c1": GainRange(
        0.01,
        10.0,
        True,
        f"alpha1 = J11^-1(-c1 e1 + eta1d_dot) (Eq. 16): {TIME_CONSTANT}; Table 3's 0.15, 0.12 inside",
        "eta1",
    ),
    "c2": GainRange(
        0.01,
        100.0,
        True,
        "rate of the velocity loop e2 (Eq. 16): Table 3's 90 inside; the top keeps c2 dt <= 1 at dt = 0.01 s, "
        "inside RK4's stability interval (|lambda dt| < 2.78); four decades, so log",
        "nu1",
    ),
    "c3": GainRange(
        0.01,
        10.0,
        True,
        f"alpha2 = J22^-1(-c3 e3 + eta2d_dot) (Eq. 17): {TIME_CONSTANT}; Table 3's 0.2 inside",
        "eta2",
        True,
    ),
    "c4": GainRange(
        0.01,
        100.0,
        True,
        "rate of the velocity loop e4 (Eq. 17): Table 3's 0.1 inside; the top as for c2; four decades, so log",
        "nu2",
        True,
    ),
    "alpha": GainRange(0.1, 10.0, True, "weight of tau1 (Eq. 15): 1 applies Eq. (16) as derived; a decade either side"),
    "beta": GainRange(
        1e-4,
        1.0,
        True,
        "weight of tau2 (Eq. 15): g2^-1 is about 80 times g1^-1 for Table 2 (scenarios/case1.toml), so about "
        "0.01 puts both subsystems' forces on one scale; 1e-4 to 1, four decades, so log",
        needs_subsystem2=True,
    ),
}

# nonlinear MPC (auvctl/controllers/nmpc.py): weights of its stage cost; horizon and rate held
NMPC: dict[str, GainRange] = {
    "q_eta": GainRange(
        1.0,
        1e4,
        True,
        "weight of the squared position error against r on the squared thrust: from 1 (0.1 m costs what 0.3 N "
        "does at r = 1e-3) to 1e4 (what 300 N does, beyond a T200's 51 N: the limits, not the weight, bind); "
        "one value for x, y, z and psi (per axis with --space); four decades, so log",
    ),
    "q_nu": GainRange(
        0.01,
        1e3,
        True,
        "weight of the squared body-velocity error: 0.01 (position only) to 1e3 (velocity tracking dominates a "
        "q_eta of 100, an over-damped response); the helix's 10 (a 1 % overshoot of its 2 m start, 21 % with 1) "
        "inside; five decades, so log",
    ),
    "r": GainRange(
        1e-5,
        1e-1,
        True,
        "weight of the squared input: at 1e-1 a thruster's 50 N costs 250 per interval, more than a 1 m error "
        "at q_eta = 100 (the controller barely moves); at 1e-5 the thrust is all but free; four decades, so log",
    ),
    "terminal": GainRange(
        1.0,
        100.0,
        True,
        "factor on Q at the last stage, which stands in for the cost beyond the horizon: 1 (none) to 100 "
        "(the helix's solves then take twice as long); two decades, so log",
    ),
    "rate": GainRange(
        2.0,
        50.0,
        True,
        "solves per second",
        held=(
            "the rate sets the wall time (one solve per period): tuned, it trades real time for tracking, "
            "which the objective does not see; held (name it in --space to tune it)"
        ),
    ),
    "horizon": GainRange(
        5.0,
        40.0,
        True,
        "intervals predicted",
        held="an integer (the tuner draws floats) that sets the solve time: held (name it in --space to tune it)",
    ),
    "tau_max": GainRange(
        1.0,
        1e3,
        True,
        "per-DOF force bound",
        held="a limit of the actuators, not a gain: held at the scenario's value",
    ),
    "max_iter": GainRange(10.0, 1e3, True, "IPOPT's iteration limit", held="a solver option, not a gain: held"),
    "tol": GainRange(1e-9, 1e-3, True, "IPOPT's tolerance", held="a solver option, not a gain: held"),
}

# PID (auvctl/controllers/pid.py): pole placement Kp = m w_n^2, Kd = 2 zeta w_n m - d, Ki = Kp w_n / 10
PID: dict[str, GainRange] = {
    "w_n": GainRange(
        0.05,
        5.0,
        True,
        "closed-loop natural frequency of the pole placement (Fossen 2021, Ch. 15): from 0.05 rad/s (a 20 s time "
        "constant, the slowest a 60-100 s scenario sees settle) to 5 rad/s (w_n dt = 0.05 at dt = 0.01 s; a 1 m "
        "error then asks m w_n^2 = 500 N of a BlueROV2 Heavy, beyond its thrusters); two decades, so log",
        "actuated",
    ),
    "zeta": GainRange(
        0.3,
        3.0,
        True,
        "relative damping of the pole placement: from 0.3 (underdamped, 37 % overshoot of the second-order part) "
        "to 3 (overdamped, one slow pole); a decade around the critical 1, so log",
    ),
}

# LQR (auvctl/controllers/lqr.py): Bryson's rule, Q_ii = 1 / x_i,max^2, R_jj = 1 / tau_j,max^2
LQR: dict[str, GainRange] = {
    "position_error": GainRange(
        0.01,
        1.0,
        True,
        "Bryson's rule (Fossen 2021, Ch. 16): the largest acceptable position error, from 1 cm (a tight "
        "station) to 1 m (a loose track, half the helix radius); two decades, so log",
        "actuated",
    ),
    "velocity_error": GainRange(
        0.01,
        1.0,
        True,
        "Bryson's rule: the largest acceptable velocity error, from 0.01 m/s to 1 m/s (a BlueROV2 Heavy's "
        "top speed); two decades, so log",
        "actuated",
    ),
    "integral_error": GainRange(
        0.01,
        10.0,
        True,
        "Bryson's rule on the integrator: from 0.01 m s (fast integral action) to 10 m s (all but none); "
        "three decades, so log",
        "actuated",
    ),
    "force": GainRange(
        1.0,
        200.0,
        True,
        "Bryson's rule on the inputs: 1 N to 200 N",
        axes="actuated",
        held=(
            "scaling every x_max and tau_max by the same factor leaves K unchanged (Q and R scale together), so "
            "with the three state weights tuned, force adds nothing: held at the scenario's value (name it in "
            "--space to tune it)"
        ),
    ),
}

__all__ = ["BACKSTEPPING", "HSMC", "LQR", "NMPC", "PID", "TIME_CONSTANT", "GainRange"]

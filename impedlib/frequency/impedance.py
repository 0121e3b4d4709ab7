"""Mechanical and electrical impedance: Z(s), Y(s), the force-voltage analogy, phasors, resonance.

Conventions (the two impedance forms, docs/conventions.md)
----------------------------------------------------------
* **Position-form impedance** ``F/X = m s^2 + b s + k`` (N/m): force out, displacement in.
* **Velocity-form impedance** ``F/V = m s + b + k/s`` (N s/m): force out, velocity in. This is the
  lecture's definition Z = F/v, and the one that passivity (positive-realness) applies to.
* **Admittance** ``X/F = 1/(m s^2 + b s + k)`` (m/N), the lecture's Y(s) (a compliance);
  the velocity admittance is ``V/F = s/(m s^2 + b s + k)`` (m/(N s)).
* ``F`` is the force the environment applies ON the robot (f_int), ``V`` the robot's velocity along it.
* **Frequencies are in rad/s everywhere**; phases are in degrees unless ``deg=False`` asks for radians.

Force-voltage analogy: force <-> voltage, velocity <-> current, mass m <-> inductance L,
damping b <-> resistance R, stiffness k <-> 1/capacitance 1/C, so that the series RLC impedance
``R + L s + 1/(C s)`` equals the mechanical velocity-form impedance ``m s + b + k/s``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import control as ct
import numpy as np

from ..errors import ParameterError
from ._poly import _cancel, _eval_jw, _make_tf, _mbk, _omega, _poly_jw, _scalar, _siso, _trim

__all__ = [
    "admittance",
    "velocity_admittance",
    "impedance",
    "resistor",
    "inductor",
    "capacitor",
    "series",
    "parallel",
    "electrical_impedance",
    "mechanical_to_electrical",
    "electrical_to_mechanical",
    "phasor",
    "magnitude_phase",
    "natural_frequency",
    "damping_ratio",
    "resonance",
]

_FORMS = ("position", "velocity")


# mechanical impedance and admittance ----------------------------------------------------------------------
def admittance(m: float, b: float, k: float, *, name: str = "Y_msd") -> ct.TransferFunction:
    """Admittance (compliance) X/F = 1 / (m s^2 + b s + k) of a mass-spring-damper, in m/N.

    Parameters
    ----------
    m, b, k : float
        Mass (kg), viscous damping (N s/m) and stiffness (N/m), all non-negative and not all zero
        (m = 0 gives a spring-damper, k = 0 a mass-damper).
    name : str
        Name of the returned system.

    Returns
    -------
    control.TransferFunction
        ``1 / (m s^2 + b s + k)``: displacement (m) out per force (N) in.

    See Also
    --------
    impedance : the reciprocal of the position form, F/X = m s^2 + b s + k.
    velocity_admittance : V/F = s X/F.

    Examples
    --------
    >>> Y = admittance(1.0, 0.4, 4.0)
    >>> Y.name, abs(complex(Y(2j)))     # at omega_n = 2 rad/s, |Y| = 1/(b omega_n)
    ('Y_msd', 1.25)
    """
    m, b, k = _mbk(m, b, k)
    return _make_tf([1.0], [m, b, k], name)


def velocity_admittance(m: float, b: float, k: float, *, name: str = "Yv_msd") -> ct.TransferFunction:
    """Velocity admittance V/F = s / (m s^2 + b s + k) of a mass-spring-damper, in m/(N s).

    It is the reciprocal of the velocity-form impedance :func:`impedance` (``form="velocity"``).

    Parameters
    ----------
    m, b, k : float
        Mass (kg), viscous damping (N s/m) and stiffness (N/m), all non-negative and not all zero.
    name : str
        Name of the returned system.

    Returns
    -------
    control.TransferFunction
        ``s / (m s^2 + b s + k)``: velocity (m/s) out per force (N) in.

    See Also
    --------
    admittance : the displacement form X/F.
    impedance : the reciprocal, F/V.

    Examples
    --------
    >>> Yv = velocity_admittance(1.0, 0.4, 4.0)
    >>> complex(Yv(2j))                 # at resonance V/F = 1/b, real
    (2.5+0j)
    """
    m, b, k = _mbk(m, b, k)
    return _make_tf([1.0, 0.0], [m, b, k], name)


def impedance(m: float, b: float, k: float, form: str = "velocity", *,
              name: str | None = None) -> ct.TransferFunction:
    """Mechanical impedance of a mass-spring-damper, in either of its two forms (docs/conventions.md).

    Parameters
    ----------
    m, b, k : float
        Mass (kg), damping (N s/m), stiffness (N/m); non-negative, not all zero.
    form : {"velocity", "position"}
        ``"velocity"``: ``F/V = m s + b + k/s`` (N s/m), the lecture's Z = F/v and the form that
        passivity tests apply to. ``"position"``: ``F/X = m s^2 + b s + k`` (N/m), an improper
        transfer function (fine for frequency responses, not for simulation).
    name : str, optional
        Defaults to ``"Zv_msd"`` (velocity form) or ``"Zx_msd"`` (position form).

    Returns
    -------
    control.TransferFunction
        Z(s), named: F/V (N s/m) or F/X (N/m).

    Raises
    ------
    ParameterError
        Negative or all-zero parameters, or an unknown ``form``.

    See Also
    --------
    admittance : the position-form reciprocal X/F = 1 / (m s^2 + b s + k).

    Examples
    --------
    >>> Zv = impedance(1.0, 0.4, 4.0)              # velocity form
    >>> complex(Zv(2j))                            # real (= b) at omega_n
    (0.4+0j)
    >>> Zx = impedance(1.0, 0.4, 4.0, form="position")
    >>> Zx.name, complex(Zx(2j))
    ('Zx_msd', 0.8j)
    """
    if not isinstance(form, str) or form not in _FORMS:
        raise ParameterError(f"form must be 'velocity' (F/V = m s + b + k/s) or 'position' "
                             f"(F/X = m s^2 + b s + k), got {form!r}")
    m, b, k = _mbk(m, b, k)
    if form == "position":
        return _make_tf([m, b, k], [1.0], name or "Zx_msd")
    return _make_tf([m, b, k], [1.0, 0.0], name or "Zv_msd")


# electrical impedance and the force-voltage analogy -------------------------------------------------------
def resistor(R: float, *, name: str = "Z_R") -> ct.TransferFunction:
    """Impedance Z(s) = R of a resistor (ohm); R >= 0.

    Parameters
    ----------
    R : float
        The resistance (ohm), >= 0.
    name : str
        Name of the returned system.

    Returns
    -------
    control.TransferFunction
        Z(s) = R (ohm).

    Examples
    --------
    >>> complex(resistor(50.0)(1j))
    (50+0j)
    """
    return _make_tf([_scalar(R, "R", nonnegative=True)], [1.0], name)


def inductor(L: float, *, name: str = "Z_L") -> ct.TransferFunction:
    """Impedance Z(s) = L s of an inductor (L in henry, Z in ohm); L > 0.

    Parameters
    ----------
    L : float
        The inductance (H), > 0.
    name : str
        Name of the returned system.

    Returns
    -------
    control.TransferFunction
        Z(s) = L s (ohm).

    Examples
    --------
    >>> complex(inductor(0.5)(2j))
    1j
    """
    return _make_tf([_scalar(L, "L", positive=True), 0.0], [1.0], name)


def capacitor(C: float, *, name: str = "Z_C") -> ct.TransferFunction:
    """Impedance Z(s) = 1 / (C s) of a capacitor (C in farad, Z in ohm); C > 0.

    Parameters
    ----------
    C : float
        The capacitance (F), > 0.
    name : str
        Name of the returned system.

    Returns
    -------
    control.TransferFunction
        Z(s) = 1 / (C s) (ohm).

    Examples
    --------
    >>> complex(capacitor(0.5)(2j))
    -1j
    """
    return _make_tf([1.0], [_scalar(C, "C", positive=True), 0.0], name)


def _collect(Z: Sequence, func: str) -> list[tuple[np.ndarray, np.ndarray]]:
    if len(Z) == 1 and isinstance(Z[0], (list, tuple)):
        Z = tuple(Z[0])
    if len(Z) == 0:
        raise ParameterError(f"{func}() needs at least one impedance")
    return [_siso(z, f"Z[{i}]") for i, z in enumerate(Z)]


def series(*Z, name: str = "Z_series") -> ct.TransferFunction:
    """Series connection: Z = Z_1 + Z_2 + ... (same current/velocity, voltages/forces add).

    Parameters
    ----------
    *Z : control.TransferFunction or float
        SISO impedances (a list or tuple of them is accepted too).
    name : str
        Name of the result.

    Returns
    -------
    control.TransferFunction
        The sum Z_1 + Z_2 + ... (in the parts' common unit).

    See Also
    --------
    parallel : the parallel connection.

    Examples
    --------
    >>> Z = series(resistor(2.0), inductor(1.0), capacitor(0.25))    # 2 + s + 4/s
    >>> complex(Z(2j))
    (2+0j)
    """
    parts = _collect(Z, "series")
    num, den = np.array([0.0]), np.array([1.0])
    for n_i, d_i in parts:
        num = np.polyadd(np.polymul(num, d_i), np.polymul(n_i, den))
        den = np.polymul(den, d_i)
    return _make_tf(num, den, name)


def parallel(*Z, name: str = "Z_parallel") -> ct.TransferFunction:
    """Parallel connection: 1/Z = 1/Z_1 + 1/Z_2 + ... as one rational function (common factors cancelled).

    With Z_i = N_i/D_i, Z = prod(N_i) / sum_i(D_i prod_{j != i} N_j). A zero impedance (a short) makes
    the whole combination zero.

    Parameters
    ----------
    *Z : control.TransferFunction or float
        SISO impedances (a list or tuple of them is accepted too).
    name : str
        Name of the result.

    Returns
    -------
    control.TransferFunction
        Z = 1 / (1/Z_1 + 1/Z_2 + ...) (in the parts' common unit).

    See Also
    --------
    series : the series connection Z_1 + Z_2 + ...

    Examples
    --------
    >>> Z = parallel(resistor(1.0), capacitor(1.0))    # R / (1 + R C s)
    >>> Z.num[0][0], Z.den[0][0]
    (array([1.]), array([1., 1.]))
    """
    parts = _collect(Z, "parallel")
    num = np.array([1.0])
    for n_i, _ in parts:
        num = np.polymul(num, n_i)
    den = np.array([0.0])
    for i, (_, d_i) in enumerate(parts):
        term = d_i
        for j, (n_j, _) in enumerate(parts):
            if j != i:
                term = np.polymul(term, n_j)
        den = np.polyadd(den, term)
    if not np.any(_trim(num)):
        return ct.tf([0.0], [1.0], name=name)
    return _make_tf(num, den, name)


def electrical_impedance(R: float | None = None, L: float | None = None, C: float | None = None,
                         topology: str = "series", *, name: str | None = None) -> ct.TransferFunction:
    """Impedance of the R, L, C elements that are given (not None), all in series or all in parallel.

    Parameters
    ----------
    R : float, optional
        Resistance (ohm), >= 0.
    L : float, optional
        Inductance (H), > 0.
    C : float, optional
        Capacitance (F), > 0.
    topology : {"series", "parallel"}
        How the given elements are connected.
    name : str, optional
        Name of the result (default ``"Z_series"`` or ``"Z_parallel"``).

    Returns
    -------
    control.TransferFunction
        The impedance (ohm).

    Examples
    --------
    >>> Z = electrical_impedance(R=2.0, L=1.0, C=0.25)               # series RLC: 2 + s + 4/s
    >>> complex(Z(2j))
    (2+0j)
    >>> Zp = electrical_impedance(R=1.0, C=1.0, topology="parallel")  # 1/(s + 1)
    >>> complex(Zp(1j))
    (0.5-0.5j)
    """
    if topology not in ("series", "parallel"):
        raise ParameterError(f"topology must be 'series' or 'parallel', got {topology!r}")
    parts = []
    if R is not None:
        parts.append(resistor(R))
    if L is not None:
        parts.append(inductor(L))
    if C is not None:
        parts.append(capacitor(C))
    if not parts:
        raise ParameterError("electrical_impedance needs at least one of R, L, C")
    name = name or f"Z_{topology}"
    return series(*parts, name=name) if topology == "series" else parallel(*parts, name=name)


def mechanical_to_electrical(m: float, b: float, k: float) -> tuple[float, float, float]:
    """Force-voltage analogy: (m, b, k) -> (L, R, C) = (m, b, 1/k).

    The series RLC impedance R + L s + 1/(C s) then equals the velocity-form impedance m s + b + k/s.
    ``k = 0`` (no spring) maps to ``C = inf`` (a capacitor that is a short circuit).

    Parameters
    ----------
    m, b, k : float
        Mass (kg), viscous damping (N s/m) and stiffness (N/m), all non-negative and not all zero.

    Returns
    -------
    (L, R, C) : tuple of float
        Inductance (H), resistance (ohm) and capacitance (F) of the analogous series RLC circuit.

    See Also
    --------
    electrical_to_mechanical : the inverse map.

    Examples
    --------
    >>> mechanical_to_electrical(2.0, 0.5, 8.0)
    (2.0, 0.5, 0.125)
    """
    m, b, k = _mbk(m, b, k)
    return m, b, (math.inf if k == 0 else 1.0 / k)


def electrical_to_mechanical(L: float, R: float, C: float) -> tuple[float, float, float]:
    """Inverse force-voltage analogy: (L, R, C) -> (m, b, k) = (L, R, 1/C); ``C = inf`` gives k = 0.

    Parameters
    ----------
    L : float
        Inductance (H), >= 0.
    R : float
        Resistance (ohm), >= 0.
    C : float
        Capacitance (F), > 0, or ``inf`` (no spring).

    Returns
    -------
    (m, b, k) : tuple of float
        Mass (kg), damping (N s/m), stiffness (N/m).

    See Also
    --------
    mechanical_to_electrical : the forward map.

    Examples
    --------
    >>> electrical_to_mechanical(2.0, 0.5, 0.125)
    (2.0, 0.5, 8.0)
    """
    L = _scalar(L, "L", nonnegative=True)
    R = _scalar(R, "R", nonnegative=True)
    try:
        C = float(C)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"C must be a positive number (farad) or inf, got {C!r}") from exc
    if not C > 0 or math.isnan(C):
        raise ParameterError(f"C must be positive (farad) or inf, got {C!r}")
    k = 0.0 if math.isinf(C) else 1.0 / C
    return _mbk(L, R, k)


# phasors ---------------------------------------------------------------------------------------------------
def phasor(Z, omega):
    """The complex value Z(j omega) of a SISO system at frequency ``omega`` (rad/s).

    Parameters
    ----------
    Z : control.TransferFunction
        A SISO system (improper ones, such as the position-form impedance, are fine).
    omega : float or array_like
        Frequency in rad/s (not Hz).

    Returns
    -------
    complex or numpy.ndarray of complex
        Z(j omega); ``inf`` at a pole on the imaginary axis.

    Examples
    --------
    >>> phasor(impedance(1.0, 0.4, 4.0), 2.0)       # velocity form at omega_n: just b
    (0.4+0j)
    """
    num, den = _siso(Z, "Z")
    w = _omega(omega)
    val = _eval_jw(num, den, w)
    return complex(val) if w.ndim == 0 else val


def magnitude_phase(Z, omega, deg: bool = True):
    """Magnitude |Z(j omega)| and phase angle of Z(j omega) at ``omega`` (rad/s).

    Parameters
    ----------
    Z : control.TransferFunction
        SISO system. The magnitude is in the system's own units (m/N for the admittance X/F,
        N s/m for a velocity-form impedance, N/m for a position-form one).
    omega : float or array_like
        Frequency in rad/s.
    deg : bool
        Phase in degrees (default) or radians, wrapped to (-180, 180] (or (-pi, pi]).

    Returns
    -------
    mag, phase : float or numpy.ndarray
        |Z(j omega)| in the system's units and the phase (deg or rad); floats for a scalar ``omega``,
        arrays shaped like ``omega`` otherwise.

    Notes
    -----
    At a pole on the imaginary axis the magnitude is ``inf`` and the phase is that of the limit from
    above, omega -> omega_p+: -90 deg for a spring's k/s at omega = 0 (Z -> -j inf), not the 0 deg
    that ``numpy.angle(inf)`` would give.

    Examples
    --------
    >>> mag, ph = magnitude_phase(admittance(1.0, 0.4, 4.0), 2.0)   # at omega_n the phase is -90 deg
    >>> round(mag, 6), round(ph, 6)
    (1.25, -90.0)
    >>> magnitude_phase(impedance(1.0, 0.0, 4.0), 0.0)               # m s + k/s at its pole omega = 0
    (inf, -90.0)
    """
    val = np.asarray(phasor(Z, omega))
    mag = np.abs(val)
    ph = np.angle(val)
    pole = ~np.isfinite(val)
    if np.any(pole):
        # at a pole on the imaginary axis the phase is that of the limit omega -> omega_p from above
        # (k/s at omega -> 0+: -j inf, i.e. -90 deg), read off just above the pole where it dominates
        num, den = _siso(Z, "Z")
        w_p = np.broadcast_to(_omega(omega), val.shape)[pole]
        ph = np.array(ph, dtype=float)
        ph[pole] = np.angle(_eval_jw(num, den, w_p + 1e-7 * (1.0 + np.abs(w_p))))
    ph = np.where(ph <= -np.pi, ph + 2 * np.pi, ph)
    if deg:
        ph = np.degrees(ph)
    if val.ndim == 0:
        return float(mag), float(ph)
    return mag, ph


# second-order characteristics -------------------------------------------------------------------------------
def _mbk_strict(m, b, k) -> tuple[float, float, float]:
    return (_scalar(m, "m", positive=True), _scalar(b, "b", nonnegative=True),
            _scalar(k, "k", positive=True))


def natural_frequency(m: float, b: float, k: float) -> float:
    """Undamped natural frequency omega_n = sqrt(k/m) in rad/s (m > 0, k > 0; b does not enter).

    Parameters
    ----------
    m, b, k : float
        Mass (kg) > 0, damping (N s/m) >= 0, stiffness (N/m) > 0.

    Returns
    -------
    float
        omega_n (rad/s).

    Examples
    --------
    >>> natural_frequency(1.0, 0.4, 4.0)
    2.0
    """
    m, b, k = _mbk_strict(m, b, k)
    return math.sqrt(k / m)


def damping_ratio(m: float, b: float, k: float) -> float:
    """Damping ratio zeta = b / (2 sqrt(k m)) (dimensionless; m > 0, k > 0, b >= 0).

    Parameters
    ----------
    m, b, k : float
        Mass (kg) > 0, damping (N s/m) >= 0, stiffness (N/m) > 0.

    Returns
    -------
    float
        zeta (dimensionless): below 1 underdamped, 1 critically damped, above 1 overdamped.

    Examples
    --------
    >>> damping_ratio(1.0, 0.4, 4.0)
    0.1
    """
    m, b, k = _mbk_strict(m, b, k)
    return b / (2.0 * math.sqrt(k * m))


def _resonance_tf(sys) -> tuple[float, float]:
    num, den = _siso(sys, "sys")
    num, den = _cancel(num, den)
    if len(num) > len(den):
        return math.inf, math.inf
    poles = np.roots(den) if len(den) > 1 else np.array([])
    axis = poles[np.abs(poles.real) <= 1e-12 * (1.0 + np.abs(poles))]
    if axis.size:
        w = float(np.min(np.abs(axis.imag)))
        return w, math.inf
    # |G(jw)|^2 = P(w)/Q(w), even polynomials in w; stationary points solve P'Q - PQ' = 0.
    nw = _poly_jw(num)
    dw = _poly_jw(den)
    P = np.real(np.polymul(nw, np.conj(nw)))
    Q = np.real(np.polymul(dw, np.conj(dw)))
    cand = [0.0]
    stat = _trim(np.polysub(np.polymul(np.polyder(P), Q), np.polymul(P, np.polyder(Q))))
    if len(stat) > 1:
        r = np.roots(stat)
        cand += [float(x.real) for x in r if abs(x.imag) <= 1e-7 * (1 + abs(x)) and x.real > 0]
    w = np.array(cand)
    mags = np.abs(_eval_jw(num, den, w))
    i = int(np.argmax(mags))
    best_w, best = float(w[i]), float(mags[i])
    if len(num) == len(den):  # |G| tends to |lead ratio| at infinity
        lim = abs(num[0] / den[0])
        if lim > best * (1 + 1e-12):
            return math.inf, lim
    return best_w, best


def resonance(m, b: float | None = None, k: float | None = None) -> tuple[float, float]:
    """Peak of the admittance magnitude |Y(j omega)|, Y = X/F = 1/(m s^2 + b s + k).

    omega_r = omega_n sqrt(1 - 2 zeta^2) and |Y|_max = 1 / (2 k zeta sqrt(1 - zeta^2)) when
    zeta < 1/sqrt(2); otherwise |Y(j omega)| decreases monotonically and the peak is at omega = 0,
    |Y(0)| = 1/k (this function then returns ``(0.0, 1/k)``). With b = 0 the peak is infinite at omega_n.

    Parameters
    ----------
    m : float or control.TransferFunction
        Mass (kg), with ``b`` (N s/m) and ``k`` (N/m); or a SISO transfer function whose peak magnitude
        over omega >= 0 is computed exactly (stationary points of |G(j omega)|^2); then b and k must be
        omitted. An improper system or a pole on the imaginary axis gives an infinite peak.
    b : float, optional
        Damping (N s/m), >= 0, when ``m`` is a mass.
    k : float, optional
        Stiffness (N/m), > 0, when ``m`` is a mass.

    Returns
    -------
    (omega_peak, peak) : tuple of float
        Peak frequency (rad/s) and peak magnitude (m/N for the admittance; the system's units otherwise).

    Examples
    --------
    >>> w_r, peak = resonance(1.0, 0.4, 4.0)       # zeta = 0.1
    >>> round(w_r, 6), round(peak, 6)
    (1.979899, 1.256297)
    >>> resonance(1.0, 4.0, 4.0)                   # zeta = 1: peak at omega = 0
    (0.0, 0.25)
    """
    if isinstance(m, (ct.TransferFunction, ct.StateSpace)):
        if b is not None or k is not None:
            raise ParameterError("resonance(sys) takes no b or k when given a transfer function")
        return _resonance_tf(m)
    if b is None or k is None:
        raise ParameterError("resonance needs m, b and k (or a single transfer function)")
    m, b, k = _mbk_strict(m, b, k)
    wn = math.sqrt(k / m)
    zeta = b / (2.0 * math.sqrt(k * m))
    if zeta == 0.0:
        return wn, math.inf
    if zeta < 1.0 / math.sqrt(2.0):
        return wn * math.sqrt(1.0 - 2.0 * zeta**2), 1.0 / (2.0 * k * zeta * math.sqrt(1.0 - zeta**2))
    return 0.0, 1.0 / k

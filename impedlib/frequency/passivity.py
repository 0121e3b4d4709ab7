"""Passivity of a port and stability of two coupled ports.

* :func:`is_positive_real`: is a velocity-form impedance Z(s) = F/V positive real (passive)?
* :func:`coupled_stability`: is a robot port coupled to an environment stable?

Neither cancels a right-half-plane pole-zero pair silently: a cancelled factor is a hidden mode of the
system (unstable when the cancelled pole is in the right half-plane), so it is reported in the result's
``cancelled`` field and in its ``reason``, and the verdict is negative.

References
----------
B. D. O. Anderson and S. Vongpanitlerd, Network Analysis and Synthesis (1973), ch. 5 (positive-real functions).
J. E. Colgate and N. Hogan, "Robust control of dynamically interacting systems", Int. J. Control 48 (1988).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from ..errors import ParameterError
from ._poly import _cancel, _omega, _poly_jw, _scalar, _siso, _trim

__all__ = ["PositiveRealResult", "is_positive_real", "CoupledStabilityResult", "coupled_stability"]


def _fmt(p: complex) -> str:
    """A root for a message: a real number when it is real."""
    return f"{p.real:.4g}" if p.imag == 0 else f"{p:.4g}"


def _factor(p: complex) -> str:
    """The factor (s - p) for a message: "(s - 1)", "(s + 2)", "(s - (1+2j))"."""
    if p.imag != 0:
        return f"(s - ({p:.4g}))"
    return f"(s - {p.real:.4g})" if p.real >= 0 else f"(s + {-p.real:.4g})"


def _factors(roots) -> str:
    """The factors (s - p) of the given roots, for a message."""
    return " ".join(_factor(complex(p)) for p in roots)


@dataclass(frozen=True)
class PositiveRealResult:
    """Verdict of :func:`is_positive_real`; truthy exactly when Z is positive real.

    Its fields are also the constructor's parameters.

    Parameters
    ----------
    positive_real : bool
        The verdict.
    min_real_part : float
        Smallest Re Z(j omega) found over omega >= 0 (units of Z; N s/m for a mechanical impedance).
    omega_min : float
        Frequency (rad/s) where it occurs (``inf`` for the limit omega -> infinity).
    reason : str
        Why, in words.
    cancelled : numpy.ndarray
        Poles of Z that a zero cancelled exactly (complex, 1/s), empty when none. A cancelled pole in the
        closed right half-plane is a hidden mode the port's transfer function does not show: Z is then not
        declared positive real.

    Examples
    --------
    >>> from impedlib.frequency import impedance
    >>> res = is_positive_real(impedance(1.0, 0.5, 4.0))      # Re Z(j omega) = b = 0.5 N s/m
    >>> bool(res), float(res.min_real_part)
    (True, 0.5)
    """

    positive_real: bool
    min_real_part: float
    omega_min: float
    reason: str
    cancelled: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex), repr=False)

    def __bool__(self) -> bool:
        return bool(self.positive_real)


def is_positive_real(Z, omega=None, tol: float = 1e-9) -> PositiveRealResult:
    """Test whether a velocity-form impedance Z(s) = F/V is positive real (passive).

    A real rational Z(s) is positive real iff (Anderson & Vongpanitlerd 1973, Thm 5.2.3):

    1. Z has no poles in the open right half-plane;
    2. poles on the imaginary axis (including s = 0, e.g. the k/s of a spring, and s = infinity, e.g. the
       m s of a mass) are simple with real, positive residues;
    3. Re Z(j omega) >= 0 for every omega that is not a pole.

    Condition 3 is checked exactly: the minimum of Re Z(j omega) is sought among omega = 0, the limit
    omega -> infinity and the real stationary points of the rational function Re Z(j omega), and also on
    the grid ``omega`` (default: 400 log-spaced points spanning the system's poles and zeros).

    Parameters
    ----------
    Z : control.TransferFunction
        SISO velocity-form impedance (N s/m for a mechanical port, ohm for an electrical one).
    omega : array_like, optional
        Extra frequencies (rad/s) to test.
    tol : float
        Relative tolerance, applied frequency by frequency: Re Z(j omega) counts as non-negative when
        ``Re Z(j omega) >= -(tol * |Z(j omega)| + 1000 eps * T(omega))``, i.e. the phase of Z stays within
        90 deg + ``tol`` rad, up to the round-off of the sum forming Re Z (``T`` bounds the size of its
        terms). So a lossless Z (k/s, an LC tank) passes, while a small negative damping next to large
        mass and spring terms (m s - 5e-5 + 1e4/s) is rejected: at resonance |Z| = 5e-5 N s/m. At
        omega -> infinity with a mass term (|Z| infinite) only the round-off allowance applies. A pole
        with |Re p| <= tol * (1 + |p|) counts as being on the imaginary axis.

    Returns
    -------
    PositiveRealResult
        Truthy when Z is positive real; carries the smallest real part, where, and the reason.

    Raises
    ------
    ParameterError
        Z grows faster than s (improper by two or more). That is what a position-form impedance
        F/X = m s^2 + b s + k looks like; its phase reaches 180 degrees and a positive-real test on it is
        meaningless: use the velocity form F/V = m s + b + k/s (docs/conventions.md).

    See Also
    --------
    coupled_stability : what a (non-)positive-real port means once it touches an environment.

    Examples
    --------
    >>> from impedlib.frequency import impedance
    >>> bool(is_positive_real(impedance(1.0, 0.5, 10.0)))          # m s + b + k/s
    True
    >>> r = is_positive_real(ct.tf([1, -0.5, 10], [1, 0], name="Z_neg"))   # negative damping
    >>> bool(r), round(r.min_real_part, 6)
    (False, -0.5)
    """
    num, den = _siso(Z, "Z")
    hidden: list[complex] = []
    num, den = _cancel(num, den, cancelled=hidden)
    cancelled = np.array(hidden, dtype=complex)
    if not np.any(num):
        return PositiveRealResult(True, 0.0, 0.0, "Z = 0 (a short) is trivially positive real", cancelled)
    excess = (len(num) - 1) - (len(den) - 1)  # degree of num minus degree of den
    if excess >= 2:
        raise ParameterError(
            f"Z grows like s^{excess} (improper by {excess}): this looks like a position-form impedance F/X "
            "(e.g. m s^2 + b s + k), whose phase reaches 180 deg; positive-realness applies to the velocity "
            "form F/V = m s + b + k/s (use impedance(m, b, k, form='velocity'), or divide by s)")
    # reference scale and grid
    poles = np.roots(den) if len(den) > 1 else np.array([], dtype=complex)
    zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    mags = np.abs(np.concatenate([poles, zeros]))
    mags = mags[mags > 0]
    lo = float(np.min(mags)) if mags.size else 1.0
    hi = float(np.max(mags)) if mags.size else 1.0
    grid = np.logspace(np.log10(lo) - 3, np.log10(hi) + 3, 400)
    if omega is not None:
        extra = np.abs(np.ravel(_omega(omega)))
        grid = np.concatenate([grid, extra])
    round_off = 1e3 * np.finfo(float).eps

    def real_min() -> tuple[float, float, float, float]:
        # Re Z(jw) = E(w)/F(w), E = Re(N(jw) conj D(jw)), F = |D(jw)|^2 (common factors cancelled, so the
        # limit at an imaginary-axis pole, e.g. omega -> 0 for k/s, is finite); minimum over 0, the real
        # stationary points (E'F - EF' = 0), the grid and omega -> infinity.
        nw, dw = _poly_jw(num), _poly_jw(den)
        f_raw = _trim(np.real(np.polymul(dw, np.conj(dw))))
        E, F = _cancel(np.real(np.polymul(nw, np.conj(dw))), f_raw)
        stat = _trim(np.polysub(np.polymul(np.polyder(E), F), np.polymul(E, np.polyder(F))))
        cand = [0.0]
        if len(stat) > 1:
            cand += [abs(float(r.real)) for r in np.roots(stat) if abs(r.imag) <= 1e-7 * (1 + abs(r))]
        w = np.concatenate([np.array(cand), grid])
        Fw = np.polyval(F, w)
        ok = np.abs(Fw) > 1e-12 * np.max(np.abs(F)) * (1 + np.abs(w)) ** (len(F) - 1)
        w, Fw = w[ok], Fw[ok]
        re = np.polyval(E, w) / Fw
        # tolerance at each frequency, from the size of the terms there: tol |Z(jw)| (a phase within
        # 90 deg + tol rad) plus round-off of the sum that forms E, bounded by the absolute values of the
        # products of the coefficients of N(jw) and D(jw)
        e_abs = np.polymul(np.abs(nw), np.abs(dw))
        with np.errstate(divide="ignore", invalid="ignore"):
            terms = np.polyval(e_abs, np.abs(w)) / np.abs(np.polyval(f_raw, w))   # same scaling as e_abs
        terms = np.where(np.isnan(terms), np.inf, terms)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            zabs = np.abs(np.polyval(num, 1j * w)) / np.abs(np.polyval(den, 1j * w))
        zabs = np.where(np.isfinite(zabs), zabs, 0.0)
        allowed = tol * zabs + round_off * terms
        i = int(np.argmin(re))
        best_w, best = float(w[i]), float(re[i])
        j = int(np.argmin(re + allowed))                   # the worst violation of the tolerance
        worst_w, worst = float(w[j]), float(re[j] + allowed[j])
        if len(E) > len(F):
            lim = math.copysign(math.inf, E[0])
        elif len(E) == len(F):
            lim = float(E[0] / F[0])
        else:
            lim = 0.0
        # at omega -> infinity: |Z| is infinite for a mass term (excess 1), so only round-off is allowed
        lim_allowed = (round_off * abs(e_abs[-len(f_raw)] / f_raw[0]) if len(e_abs) >= len(f_raw) else 0.0)
        if excess <= 0:
            lim_allowed += tol * abs(num[0] / den[0]) if excess == 0 else 0.0
        if lim + lim_allowed < worst:
            worst, worst_w = lim + lim_allowed, math.inf
        if lim < best:
            best, best_w = lim, math.inf
        return best, best_w, worst, worst_w

    min_re, w_min, margin, w_margin = real_min()

    unstable = [p for p in hidden if p.real > tol * (1.0 + abs(p))]
    if unstable:
        p = max(unstable, key=lambda z: z.real)
        return PositiveRealResult(
            False, min_re, w_min,
            f"Z has the factor {_factor(p)} in both numerator and denominator: the cancelled pole s = "
            f"{_fmt(p)} is in the open right half-plane, a hidden unstable mode, so Z is not positive real "
            f"(cancelled factors: {_factors(hidden)})", cancelled)
    # 1. open right-half-plane poles
    scale_p = 1.0 + np.abs(poles)
    rhp = poles[poles.real > tol * scale_p]
    if rhp.size:
        p = rhp[np.argmax(rhp.real)]
        return PositiveRealResult(False, min_re, w_min, f"Z has a pole in the open right half-plane at s = "
                                                         f"{complex(p):.4g} (unstable)", cancelled)
    # 2. imaginary-axis poles: simple, with positive real residues
    axis = poles[np.abs(poles.real) <= tol * scale_p]
    dden = np.polyder(den)
    for p in axis:
        if np.sum(np.abs(axis - p) <= 1e-6 * (1 + abs(p))) > 1:
            return PositiveRealResult(False, min_re, w_min,
                                      f"Z has a repeated pole on the imaginary axis at s = {complex(p):.4g}",
                                      cancelled)
        res = np.polyval(num, p) / np.polyval(dden, p)
        if abs(res.imag) > 1e-6 * abs(res) or res.real <= 0:
            return PositiveRealResult(False, min_re, w_min,
                                      f"the imaginary-axis pole s = {complex(p):.4g} has residue {complex(res):.4g}, "
                                      "not real and positive", cancelled)
    if excess == 1 and num[0] / den[0] <= 0:
        return PositiveRealResult(False, min_re, w_min,
                                  f"Z ~ {num[0] / den[0]:.4g} s at high frequency: a negative mass-like term",
                                  cancelled)
    if excess <= -2:
        return PositiveRealResult(False, min_re, w_min,
                                  f"relative degree {-excess} > 1: the phase of Z reaches beyond -90 deg "
                                  "(if this is an admittance X/F, test the velocity admittance V/F = s X/F)",
                                  cancelled)
    # 3. real part on the imaginary axis
    if margin < 0:
        where = "omega -> infinity" if math.isinf(w_min) else f"omega = {w_min:.4g} rad/s"
        return PositiveRealResult(False, min_re, w_min, f"Re Z(j omega) = {min_re:.4g} < 0 at {where}", cancelled)
    note = f" (cancelled factors: {_factors(hidden)})" if hidden else ""
    return PositiveRealResult(True, min_re, w_min,
                              "no right-half-plane poles, imaginary-axis poles simple with positive residues, "
                              "and Re Z(j omega) >= 0 for all omega" + note, cancelled)


@dataclass(frozen=True)
class CoupledStabilityResult:
    """Verdict of :func:`coupled_stability`; truthy exactly when the coupled system is stable.

    Its fields are also the constructor's parameters.

    Parameters
    ----------
    stable : bool
        All closed-loop poles have real part < -margin.
    poles : numpy.ndarray
        Closed-loop poles (1/s), sorted by decreasing real part.
    max_real : float
        The largest real part (1/s).
    margin : float
        The margin that was required (1/s).
    characteristic : numpy.ndarray
        Monic characteristic polynomial (descending powers of s).
    reason : str
        In words.
    cancelled : numpy.ndarray
        Poles of Z_robot or of the environment that a zero of the same impedance cancelled exactly
        (complex, 1/s). They are modes of the coupled system too (hidden from the port), so a cancelled
        pole with real part >= -margin makes the verdict "not stable".

    Examples
    --------
    >>> from impedlib.frequency import impedance
    >>> res = coupled_stability(impedance(1.0, 2.0, 10.0), (0.0, 5.0, 1000.0))   # robot on a stiff spring
    >>> bool(res), round(res.max_real, 9), len(res.poles)
    (True, -3.5, 2)
    """

    stable: bool
    poles: np.ndarray
    max_real: float
    margin: float
    characteristic: np.ndarray = field(repr=False)
    reason: str = ""
    cancelled: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex), repr=False)

    def __bool__(self) -> bool:
        return bool(self.stable)


def _environment(env) -> tuple[np.ndarray, np.ndarray]:
    """Velocity-form impedance (num, den) of an environment given as TF, (m, b, k) or dict."""
    if isinstance(env, (ct.TransferFunction, ct.StateSpace)):
        return _siso(env, "environment")
    if isinstance(env, dict):
        try:
            vals = (env.get("m", 0.0), env.get("b", 0.0), env.get("k", 0.0))
        except AttributeError as exc:  # pragma: no cover
            raise ParameterError("environment dict must have keys m, b, k") from exc
        unknown = set(env) - {"m", "b", "k"}
        if unknown:
            raise ParameterError(f"environment dict has unknown keys {sorted(unknown)}; use m, b, k")
    else:
        try:
            vals = tuple(env)
        except TypeError as exc:
            raise ParameterError("environment must be a velocity-form impedance (TransferFunction) or "
                                 f"(m_e, b_e, k_e), got {env!r}") from exc
        if len(vals) != 3:
            raise ParameterError(f"environment (m_e, b_e, k_e) must have 3 entries, got {len(vals)}")
    m_e = _scalar(vals[0], "m_e", nonnegative=True)
    b_e = _scalar(vals[1], "b_e", nonnegative=True)
    k_e = _scalar(vals[2], "k_e", nonnegative=True)
    # m s + b + k/s with the common s cancelled now (a damper alone is b s / s): a factor of our own
    # construction, not a hidden mode of the environment
    return _cancel(_trim(np.array([m_e, b_e, k_e])), np.array([1.0, 0.0]))


def coupled_stability(Z_robot, environment, margin: float = 0.0) -> CoupledStabilityResult:
    """Stability of a robot port coupled to an environment (they share one velocity V).

    The environment pushes the robot with F = -Z_e V while F = Z_r V at the robot's port, so the
    coupled motion obeys (Z_r + Z_e) V = 0. In position form (P = s Z, the physical state includes the
    position) the characteristic polynomial is ``Np_r Dp_e + Np_e Dp_r`` with P_r = Np_r/Dp_r and
    P_e = Np_e/Dp_e. Colgate & Hogan (1988): if Z_r is positive real (passive), the coupling is stable
    with every passive environment; if it is not, some passive environment destabilizes it.

    A pole at s = 0 appears when nothing holds the position (no spring on either side): the position
    drifts while the velocity decays; it is reported as not asymptotically stable.

    Parameters
    ----------
    Z_robot : control.TransferFunction
        Velocity-form port impedance F/V of the robot (e.g. :func:`interaction_port`).
    environment : control.TransferFunction or (m_e, b_e, k_e) or dict
        Velocity-form impedance of the environment, or the parameters of a mass-spring-damper
        (kg, N s/m, N/m) that moves with the robot.
    margin : float
        Required stability margin (1/s): stable iff every pole has real part < -margin.

    Returns
    -------
    CoupledStabilityResult
        Truthy when stable; ``.poles`` are the closed-loop poles.

    See Also
    --------
    is_positive_real : the port test that guarantees stability with every passive environment.

    Examples
    --------
    >>> from impedlib.frequency import impedance
    >>> Z = impedance(1.0, 2.0, 100.0)                      # a passive port
    >>> r = coupled_stability(Z, (0.5, 0.0, 1000.0))       # touches a stiff spring with a mass
    >>> bool(r), r.characteristic.round(6)                  # (1.5 s^2 + 2 s + 1100) / 1.5
    (True, array([  1.      ,   1.333333, 733.333333]))
    """
    margin = _scalar(margin, "margin")
    nr, dr = _siso(Z_robot, "Z_robot")
    ne, de = _environment(environment)
    if len(nr) - len(dr) >= 2:
        raise ParameterError("Z_robot grows faster than s: it looks like a position-form impedance F/X; "
                             "pass the velocity form F/V")
    if len(ne) - len(de) >= 2:
        raise ParameterError("environment grows faster than s: it looks like a position-form impedance F/X; "
                             "pass the velocity form F/V or (m_e, b_e, k_e)")
    hidden: list[complex] = []                 # modes an impedance's own pole-zero cancellation hides
    nr, dr = _cancel(nr, dr, cancelled=hidden)
    ne, de = _cancel(ne, de, cancelled=hidden)
    cancelled = np.array(hidden, dtype=complex)
    npr, dpr = _cancel(np.polymul([1.0, 0.0], nr), dr)
    npe, dpe = _cancel(np.polymul([1.0, 0.0], ne), de)
    if not np.any(npe):  # free space: no environment force at all
        npe, dpe = np.zeros(1), np.ones(1)
    if not np.any(npr):
        npr, dpr = np.zeros(1), np.ones(1)
    char = _trim(np.polyadd(np.polymul(npr, dpe), np.polymul(npe, dpr)))
    if len(char) < 2:
        raise ParameterError("the coupled system has no dynamics (the characteristic polynomial is constant)")
    char = char / char[0]
    poles = np.roots(char)
    poles = poles[np.argsort(-poles.real, kind="stable")]
    max_real = float(np.max(poles.real))
    stable = max_real < -margin
    if stable:
        reason = f"all {len(poles)} closed-loop poles have real part <= {max_real:.4g} < {-margin:.4g}"
    else:
        p = poles[0]
        reason = (f"closed-loop pole at s = {complex(p):.4g} has real part {max_real:.4g} >= {-margin:.4g}")
    bad = [p for p in hidden if p.real >= -margin]
    if bad:
        p = max(bad, key=lambda z: z.real)
        stable = False
        reason = (f"a pole-zero pair cancels in the port impedance: the hidden mode s = {_fmt(p)} (factor "
                  f"{_factor(p)}) has real part {p.real:.4g} >= {-margin:.4g}, so the coupled system is not "
                  f"stable whatever the port shows; " + reason)
    elif hidden:
        reason += f" (cancelled factors, stable hidden modes: {_factors(hidden)})"
    return CoupledStabilityResult(stable, poles, max_real, margin, char, reason, cancelled)

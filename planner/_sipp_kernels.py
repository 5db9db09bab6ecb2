"""The geometry of :mod:`planner.sipp` in numba: when a robot standing on a cell, or moving along
an edge, comes too close to a reserved motion segment (exact, from quadratics)."""

from __future__ import annotations

__all__ = ["cell_unsafe", "edge_bad", "edge_conflict", "quad_below"]

import math

import numba as nb
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]
_INF = np.inf


@nb.njit(cache=True, inline="always")
def quad_below(mx: float, my: float, nx: float, ny: float, r2: float) -> tuple[float, float, bool]:
    """The open interval of ``x`` where ``|m + n x|^2 < r2`` (``ok`` False: none)."""
    a = nx * nx + ny * ny
    b = 2.0 * (mx * nx + my * ny)
    c = mx * mx + my * my - r2
    if a <= 1e-18:
        if c < 0:
            return -_INF, _INF, True
        return 0.0, 0.0, False
    disc = b * b - 4.0 * a * c
    if disc <= 0:
        return 0.0, 0.0, False
    s = math.sqrt(disc)
    return (-b - s) / (2.0 * a), (-b + s) / (2.0 * a), True


@nb.njit(cache=True)
def edge_conflict(
    ux: float,
    uy: float,
    ax: float,
    ay: float,
    d: float,
    s0: float,
    s1: float,
    qx: float,
    qy: float,
    wx: float,
    wy: float,
    r2: float,
) -> tuple[float, float, bool]:
    """Departure times ``tau`` at which the move ``p(t) = u + a (t - tau)``, ``tau <= t <= tau +
    d``, comes closer than ``sqrt(r2)`` to the segment ``q(t) = q0 + w (t - s0)``, ``s0 <= t <=
    s1``: one interval (the projection of a convex set onto ``tau``)."""
    if not math.isfinite(s1):
        # a parked robot: too close iff some point of the move is, once the robot is there
        lo, hi, ok = quad_below(ux - qx, uy - qy, ax, ay, r2)
        lo, hi = max(lo, 0.0), min(hi, d)
        if not ok or lo > hi:
            return 0.0, 0.0, False
        return s0 - hi, _INF, True
    kx = ux - qx + wx * s0
    ky = uy - qy + wy * s0
    bx = ax - wx
    by = ay - wy
    found_lo = _INF
    found_hi = -_INF
    # the four edges of the region  tau <= t <= tau + d,  s0 <= t <= s1
    for e in range(4):
        if e == 0:  # t = tau
            mx, my, nx, ny, lo_e, hi_e = kx, ky, -wx, -wy, s0, s1
        elif e == 1:  # t = tau + d
            mx, my, nx, ny, lo_e, hi_e = kx + bx * d, ky + by * d, -wx, -wy, s0 - d, s1 - d
        elif e == 2:  # t = s0
            mx, my, nx, ny, lo_e, hi_e = kx + bx * s0, ky + by * s0, -ax, -ay, s0 - d, s0
        else:  # t = s1
            mx, my, nx, ny, lo_e, hi_e = kx + bx * s1, ky + by * s1, -ax, -ay, s1 - d, s1
        lo, hi, ok = quad_below(mx, my, nx, ny, r2)
        lo, hi = max(lo, lo_e), min(hi, hi_e)
        if ok and lo <= hi:
            found_lo = min(found_lo, lo)
            found_hi = max(found_hi, hi)
    # points inside the region where the closeness boundary is tangent to a constant tau
    bb = bx * bx + by * by
    cross_ab = ax * by - ay * bx
    if bb > 1e-18 and abs(cross_ab) > 1e-12:
        cross_kb = kx * by - ky * bx
        rb = math.sqrt(r2 * bb)
        for sign in (-1.0, 1.0):
            tau = (cross_kb + sign * rb) / cross_ab
            t_star = -((kx - ax * tau) * bx + (ky - ay * tau) * by) / bb
            if max(tau, s0) <= t_star <= min(tau + d, s1):
                found_lo = min(found_lo, tau)
                found_hi = max(found_hi, tau)
    if found_lo > found_hi:
        return 0.0, 0.0, False
    return found_lo, found_hi, True


@nb.njit(cache=True)
def edge_bad(
    cand: IntArray,
    t0: FloatArray,
    t1: FloatArray,
    p0: FloatArray,
    w: FloatArray,
    rad: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    radius: float,
    ur: float,
    uc: float,
    vr: float,
    vc: float,
    d: float,
) -> FloatArray:
    """``(k, 2)`` departure intervals (unmerged) at which the move ``u -> v`` of ``d`` seconds
    comes too close to one of the segments ``cand``."""
    out = np.empty((len(cand), 2))
    m = 0
    elo_r, ehi_r = min(ur, vr), max(ur, vr)
    elo_c, ehi_c = min(uc, vc), max(uc, vc)
    ax = (vr - ur) / d
    ay = (vc - uc) / d
    for j in range(len(cand)):
        i = cand[j]
        sep = rad[i] + radius
        gr = max(0.0, max(lo[i, 0] - ehi_r, elo_r - hi[i, 0]))
        gc = max(0.0, max(lo[i, 1] - ehi_c, elo_c - hi[i, 1]))
        if gr * gr + gc * gc >= sep * sep:
            continue
        a, b, ok = edge_conflict(
            ur, uc, ax, ay, d, t0[i], t1[i], p0[i, 0], p0[i, 1], w[i, 0], w[i, 1], sep * sep
        )
        if ok:
            out[m, 0] = a
            out[m, 1] = b
            m += 1
    return out[:m]


@nb.njit(cache=True)
def cell_unsafe(
    cand: IntArray,
    t0: FloatArray,
    t1: FloatArray,
    p0: FloatArray,
    w: FloatArray,
    rad: FloatArray,
    radius: float,
    r: float,
    c: float,
) -> FloatArray:
    """``(k, 2)`` time intervals (unmerged) during which a robot standing at ``(r, c)`` is too
    close to one of the segments ``cand``."""
    out = np.empty((len(cand), 2))
    m = 0
    for j in range(len(cand)):
        i = cand[j]
        sep = rad[i] + radius
        span = t1[i] - t0[i]
        a, b, ok = quad_below(p0[i, 0] - r, p0[i, 1] - c, w[i, 0], w[i, 1], sep * sep)
        a, b = max(a, 0.0), min(b, span)
        if ok and a <= b:
            out[m, 0] = t0[i] + a
            out[m, 1] = t0[i] + b
            m += 1
    return out[:m]

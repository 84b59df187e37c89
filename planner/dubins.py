"""Dubins shortest paths for a forward-only vehicle with a minimum turning radius.

Two independent implementations on purpose: `shortest_path` constructs the path geometrically (turning
circles and their tangents) and yields the explicit word and part lengths that plans and missions need;
`length_matrix` evaluates the closed-form normalised formulas (Shkel & Lumelsky) for all pairs at once,
which is what the distance matrix needs. Tests check that they agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.geometry import TWO_PI, Pose, wrap_2pi

WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_ANGLE_EPS = 1e-9
_TURN = {"L": 1.0, "R": -1.0}


@dataclass(frozen=True)
class DubinsPath:
    """One Dubins path: start pose, word (e.g. "LSR") and the length in metres of each of its three parts;
    or a chain of Dubins paths (a detour around a no-fly zone through intermediate poses, planner/avoid.py):
    a word of 3·n letters and 3·n part lengths."""

    start: Pose
    word: str
    lengths: tuple[float, ...]
    radius: float

    @property
    def length(self) -> float:
        return float(sum(self.lengths))

    def sample(self, ds: float) -> np.ndarray:
        """Poses [x, y, heading] along the path, at most `ds` metres apart, both ends included."""
        n = max(1, math.ceil(self.length / ds))
        return self.poses_at(np.linspace(0.0, self.length, n + 1))

    def poses_at(self, s: np.ndarray) -> np.ndarray:
        """Exact poses at arc lengths `s` (metres from the start) by integrating each part in closed form."""
        s = np.asarray(s, dtype=float)
        out = np.empty((s.size, 3))
        x, y, th = self.start.x, self.start.y, self.start.heading
        offset = 0.0
        for i, (kind, length) in enumerate(zip(self.word, self.lengths, strict=True)):
            last = i == len(self.word) - 1
            mask = (s >= offset) & ((s <= offset + length) if last else (s < offset + length))
            out[mask] = _advance(x, y, th, kind, s[mask] - offset, self.radius)
            x, y, th = _advance(x, y, th, kind, np.array([length]), self.radius)[0]
            offset += length
        return out

    @property
    def end(self) -> Pose:
        x, y, th = self.poses_at(np.array([self.length]))[0]
        return Pose(float(x), float(y), float(wrap_2pi(th)))


def _advance(x: float, y: float, th: float, kind: str, t: np.ndarray, radius: float) -> np.ndarray:
    """Poses after moving distances `t` along one part (S straight, L/R arc of `radius`)."""
    if kind == "S":
        return np.column_stack([x + t * math.cos(th), y + t * math.sin(th), np.full(t.shape, th)])
    s = _TURN[kind]
    th_t = th + s * t / radius
    return np.column_stack(
        [x + s * radius * (np.sin(th_t) - math.sin(th)), y - s * radius * (np.cos(th_t) - math.cos(th)), th_t]
    )


def _centre(p: Pose, kind: str, radius: float) -> np.ndarray:
    s = _TURN[kind]
    return np.array([p.x - s * radius * math.sin(p.heading), p.y + s * radius * math.cos(p.heading)])


def _arc(kind: str, from_heading: float, to_heading: float) -> float:
    """Turning angle (radians, in [0, 2π)) to go from one heading to another turning `kind`; a hair
    below a full turn is no turn (headings equal to rounding)."""
    a = float(wrap_2pi(_TURN[kind] * (to_heading - from_heading)))
    return 0.0 if a > TWO_PI - _ANGLE_EPS else a


def _candidates(q0: Pose, q1: Pose, radius: float) -> list[tuple[str, tuple[float, float, float]]]:
    """Every valid Dubins path of the six words (two CCC variants each), as (word, part lengths)."""
    out = []
    for word in ("LSL", "RSR", "LSR", "RSL"):
        k0, k1 = word[0], word[2]
        c0, c1 = _centre(q0, k0, radius), _centre(q1, k1, radius)
        v = c1 - c0
        d = float(np.hypot(*v))
        if k0 == k1:
            psi = math.atan2(v[1], v[0]) if d > 1e-12 else q0.heading
            straight = d
        else:
            if d < 2.0 * radius:
                continue
            straight = math.sqrt(max(d * d - 4.0 * radius * radius, 0.0))
            psi = math.atan2(v[1], v[0]) + _TURN[k0] * math.atan2(2.0 * radius, straight)
        out.append((word, (radius * _arc(k0, q0.heading, psi), straight, radius * _arc(k1, psi, q1.heading))))
    for word in ("RLR", "LRL"):
        k, km = word[0], word[1]
        c0, c1 = _centre(q0, k, radius), _centre(q1, k, radius)
        v = c1 - c0
        d = float(np.hypot(*v))
        if d > 4.0 * radius:
            continue
        base = math.atan2(v[1], v[0])
        gamma = math.acos(d / (4.0 * radius))
        s = _TURN[k]
        for sign in (1.0, -1.0):
            a = base + sign * gamma
            cm = c0 + 2.0 * radius * np.array([math.cos(a), math.sin(a)])
            n1 = (cm - c0) / (2.0 * radius)
            h1 = math.atan2(n1[1], n1[0]) + s * math.pi / 2.0
            n2 = (c1 - cm) / (2.0 * radius)
            h2 = math.atan2(n2[1], n2[0]) - s * math.pi / 2.0
            out.append(
                (
                    word,
                    (
                        radius * _arc(k, q0.heading, h1),
                        radius * _arc(km, h1, h2),
                        radius * _arc(k, h2, q1.heading),
                    ),
                )
            )
    return out


def candidate_paths(q0: Pose, q1: Pose, radius: float) -> list[DubinsPath]:
    """Every valid Dubins path from q0 to q1 (the six words, two CCC variants each), shortest first: what a
    connection that must avoid a no-fly zone tries in turn."""
    paths = [DubinsPath(q0, word, lengths, radius) for word, lengths in _candidates(q0, q1, radius)]
    return sorted(paths, key=lambda p: p.length)


def chain(paths: list[DubinsPath]) -> DubinsPath:
    """Consecutive Dubins paths (each starting where the previous ends) as one maneuver."""
    return DubinsPath(paths[0].start, "".join(p.word for p in paths), tuple(x for p in paths for x in p.lengths),
                      paths[0].radius)


def shortest_path(q0: Pose, q1: Pose, radius: float) -> DubinsPath:
    """The shortest Dubins path from q0 to q1 with turning radius `radius` (metres)."""
    if not radius > 0.0:
        raise ValueError(f"turning radius must be > 0, got {radius}")
    word, lengths = min(_candidates(q0, q1, radius), key=lambda c: sum(c[1]))
    return DubinsPath(q0, word, lengths, radius)


def length_matrix(starts: np.ndarray, goals: np.ndarray, radius: float) -> np.ndarray:
    """Shortest Dubins lengths (metres) from every start pose (N, 3) to every goal pose (M, 3): (N, M)."""
    starts = np.asarray(starts, dtype=float)
    goals = np.asarray(goals, dtype=float)
    dx = (goals[None, :, 0] - starts[:, None, 0]) / radius
    dy = (goals[None, :, 1] - starts[:, None, 1]) / radius
    s0, c0 = np.sin(starts[:, 2])[:, None], np.cos(starts[:, 2])[:, None]
    s1, c1 = np.sin(goals[:, 2])[None, :], np.cos(goals[:, 2])[None, :]
    return radius * _normalised_lengths(dx, dy, s0, c0, s1, c1)


def pair_lengths(starts: np.ndarray, goals: np.ndarray, radius: float) -> np.ndarray:
    """Shortest Dubins lengths for matching rows of starts (N, 3) and goals (N, 3): (N,)."""
    starts = np.asarray(starts, dtype=float)
    goals = np.asarray(goals, dtype=float)
    dx = (goals[:, 0] - starts[:, 0]) / radius
    dy = (goals[:, 1] - starts[:, 1]) / radius
    s0, c0 = np.sin(starts[:, 2]), np.cos(starts[:, 2])
    s1, c1 = np.sin(goals[:, 2]), np.cos(goals[:, 2])
    return radius * _normalised_lengths(dx, dy, s0, c0, s1, c1)


def _wrap(x: np.ndarray) -> np.ndarray:
    """x mod 2π (several times cheaper than np.mod here); a hair below 2π is 0, as in `_arc`."""
    y = x - TWO_PI * np.floor(x * (1.0 / TWO_PI))
    return np.where(y > TWO_PI - _ANGLE_EPS, 0.0, y)


def _normalised_lengths(
    dx: np.ndarray, dy: np.ndarray, s0: np.ndarray, c0: np.ndarray, s1: np.ndarray, c1: np.ndarray
) -> np.ndarray:
    """Closed-form shortest lengths for unit radius (Shkel & Lumelsky's six words); arrays broadcast.

    The headings come as sines and cosines so that trigonometry is paid per pose, not per pair: the
    angles α = θ0 − φ and β = θ1 − φ relative to the line of sight φ are rotated, not recomputed.
    """
    d = np.hypot(dx, dy)
    safe = np.where(d > 0.0, d, 1.0)
    cphi = np.where(d > 0.0, dx / safe, 1.0)
    sphi = np.where(d > 0.0, dy / safe, 0.0)
    sa, ca = s0 * cphi - c0 * sphi, c0 * cphi + s0 * sphi
    sb, cb = s1 * cphi - c1 * sphi, c1 * cphi + s1 * sphi
    a, b = np.arctan2(sa, ca), np.arctan2(sb, cb)
    cab = ca * cb + sa * sb
    d2 = d * d
    with np.errstate(invalid="ignore"):
        # when the two turning circles coincide the tangent direction is free: take the start heading
        y, x = cb - ca, d + sa - sb
        t_lsl = np.where(np.hypot(x, y) < 1e-12, a, np.arctan2(y, x))
        y, x = ca - cb, d - sa + sb
        t_rsr = np.where(np.hypot(x, y) < 1e-12, a, np.arctan2(y, x))
        # LSL, RSR: p² is the squared distance between the circle centres, never negative but for rounding
        p2 = np.maximum(2.0 + d2 - 2.0 * cab + 2.0 * d * (sa - sb), 0.0)
        best = _wrap(t_lsl - a) + np.sqrt(p2) + _wrap(b - t_lsl)
        p2 = np.maximum(2.0 + d2 - 2.0 * cab + 2.0 * d * (sb - sa), 0.0)
        best = np.fmin(best, _wrap(a - t_rsr) + np.sqrt(p2) + _wrap(t_rsr - b))
        # LSR
        p2 = -2.0 + d2 + 2.0 * cab + 2.0 * d * (sa + sb)
        p = np.sqrt(p2)
        t1 = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        best = np.fmin(best, np.where(p2 >= 0.0, _wrap(t1 - a) + p + _wrap(t1 - b), np.inf))
        # RSL
        p2 = -2.0 + d2 + 2.0 * cab - 2.0 * d * (sa + sb)
        p = np.sqrt(p2)
        t1 = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        best = np.fmin(best, np.where(p2 >= 0.0, _wrap(a - t1) + p + _wrap(b - t1), np.inf))
        # RLR: the middle arc is the long one (> π), as in every optimal CCC path
        c = (6.0 - d2 + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        p = TWO_PI - np.arccos(c)
        t = _wrap(a - t_rsr + p / 2.0)
        best = np.fmin(best, np.where(np.abs(c) <= 1.0, t + p + _wrap(a - b - t + p), np.inf))
        # LRL (its line-of-sight angle is the mirror of LSL's)
        c = (6.0 - d2 + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
        p = TWO_PI - np.arccos(c)
        t = _wrap(-a + t_lsl + p / 2.0)
        best = np.fmin(best, np.where(np.abs(c) <= 1.0, t + p + _wrap(b - a - t + p), np.inf))
    return best

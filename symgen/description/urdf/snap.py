"""Angle snapping: a literal that is a multiple of π/12 as its writer meant it becomes the exact multiple.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`): :func:`snap_angle` gives
the exact multiple as text ('pi/2', '-5*pi/12'), :class:`Snap` records one snap for the import's report.

The default rule (tolerance None) keeps vendors' numbers: a literal snaps only when it *is* kπ/12 as
printed, that is, it equals kπ/12 rounded (or truncated) to the literal's own last digit and has at
least ``MIN_DIGITS`` significant digits (`1.5708`, `3.14159`, `0.7854`, `1.309`; not `0.5`, which is
π/6 only to one digit), or it is within ``EXACT_SNAP`` of kπ/12 (`1.57079632679`, `6.12323e-17`, what
a float64 writer prints).  A genuine small angle (Unitree G1's `5.49e-5`) never snaps.  An explicit
tolerance (`--snap-tolerance`) snaps every literal within it instead; 0 snaps none.

May import: the standard library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import ROUND_DOWN, ROUND_HALF_EVEN, Decimal

SNAP_STEP = math.pi / 12
EXACT_SNAP = 1e-9  # rad: a literal this close to kπ/12 is kπ/12 printed by a float writer
MIN_DIGITS = 3  # significant digits a printed-precision snap needs (0.5 is not π/6, 1.57 is π/2)


@dataclass(frozen=True)
class Snap:
    where: str  # e.g. joint 'joint3' origin rpy[0]
    literal: str
    exact: str  # e.g. pi/2

    def line(self) -> str:
        off = abs(float(self.literal) - _value(self.exact))
        return f"{self.where}: {self.literal} -> {self.exact} (off by {off:.2g} rad)"


def snap_rule(tolerance: float | None) -> str:
    """The snapping rule in a few words, for the import's report and the file's header."""
    if tolerance is None:
        return f"printed as one to the literal's own precision, or within {EXACT_SNAP:g} rad"
    return f"tolerance {tolerance:g} rad"


def _value(text: str) -> float:
    """The float of a number literal or of a snapped multiple of π ('pi/2', '-5*pi/12')."""
    if "pi" not in text:
        return float(text)
    sign = -1.0 if text.startswith("-") else 1.0
    body = text.lstrip("-")
    numerator, _, denominator = body.partition("/")
    factor = float(numerator.replace("*pi", "")) if numerator != "pi" else 1.0
    return sign * factor * math.pi / (float(denominator) if denominator else 1.0)


def snap_angle(literal: str, tolerance: float | None = None) -> str | None:
    """The exact multiple of π/12 that ``literal`` stands for (as text), or None: with ``tolerance``
    None the printed-precision rule (module docstring), else the multiple within ``tolerance``."""
    value = float(literal)
    k = round(value / SNAP_STEP)
    off = abs(value - k * SNAP_STEP)
    if tolerance is not None:
        meant = tolerance > 0 and off <= tolerance
    else:
        meant = off <= EXACT_SNAP or (k != 0 and _printed(literal, k * SNAP_STEP))
    if not meant or value == k * SNAP_STEP and k == 0:
        return None
    if k == 0:
        return "0"
    g = math.gcd(abs(k), 12)
    numerator, denominator = k // g, 12 // g
    head = "pi" if numerator == 1 else "-pi" if numerator == -1 else f"{numerator}*pi"
    text = head if denominator == 1 else f"{head}/{denominator}"
    return None if text == literal else text


def _printed(literal: str, target: float) -> bool:
    """``literal`` is ``target`` rounded or truncated to the literal's last printed digit, with at least
    MIN_DIGITS significant digits (`1.5708` for π/2; `1.5707` truncated)."""
    number = Decimal(literal)
    sign, digits, exponent = number.as_tuple()
    if not isinstance(exponent, int) or len("".join(map(str, digits)).lstrip("0")) < MIN_DIGITS:
        return False
    quantum = Decimal(1).scaleb(exponent)
    exact = Decimal(target)
    return any(exact.quantize(quantum, rounding=mode) == number for mode in (ROUND_HALF_EVEN, ROUND_DOWN))

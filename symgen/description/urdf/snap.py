"""Angle snapping: a literal within the snap tolerance of a multiple of π/12 becomes the exact multiple.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`): :func:`snap_angle` gives
the exact multiple as text ('pi/2', '-5*pi/12'), :class:`Snap` records one snap for the import's report.

May import: the standard library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SNAP_STEP = math.pi / 12


@dataclass(frozen=True)
class Snap:
    where: str  # e.g. joint 'joint3' origin rpy[0]
    literal: str
    exact: str  # e.g. pi/2

    def line(self) -> str:
        off = abs(float(self.literal) - _value(self.exact))
        return f"{self.where}: {self.literal} -> {self.exact} (off by {off:.2g} rad)"


def _value(text: str) -> float:
    """The float of a number literal or of a snapped multiple of π ('pi/2', '-5*pi/12')."""
    if "pi" not in text:
        return float(text)
    sign = -1.0 if text.startswith("-") else 1.0
    body = text.lstrip("-")
    numerator, _, denominator = body.partition("/")
    factor = float(numerator.replace("*pi", "")) if numerator != "pi" else 1.0
    return sign * factor * math.pi / (float(denominator) if denominator else 1.0)


def snap_angle(literal: str, tolerance: float) -> str | None:
    """The exact multiple of π/12 within ``tolerance`` of ``literal`` (as text), or None."""
    value = float(literal)
    k = round(value / SNAP_STEP)
    if tolerance <= 0 or abs(value - k * SNAP_STEP) > tolerance or value == k * SNAP_STEP and k == 0:
        return None
    if k == 0:
        return "0"
    g = math.gcd(abs(k), 12)
    numerator, denominator = k // g, 12 // g
    head = "pi" if numerator == 1 else "-pi" if numerator == -1 else f"{numerator}*pi"
    text = head if denominator == 1 else f"{head}/{denominator}"
    return None if text == literal else text

"""The table the arm touches: a box with a contact stiffness, and flush surface patches."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import check_nonnegative, check_positive

__all__ = ["SurfacePatch", "Table", "default_damping"]


def default_damping(stiffness: float) -> float:
    """Contact damping [N s/m] used when none is given: 0.2 sqrt(k * 1 kg), i.e. a damping
    ratio of 0.1 for a 1 kg body on the surface."""
    return 0.2 * math.sqrt(stiffness * 1.0)


def _pair(name: str, value: tuple[float, float], *, positive: bool) -> tuple[float, float]:
    if len(value) != 2:
        raise InvalidParameterError(name, value, "two numbers (x, y)")
    check = check_positive if positive else _finite
    return (check(f"{name}[0]", value[0]), check(f"{name}[1]", value[1]))


def _finite(name: str, value: object) -> float:
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        raise InvalidParameterError(name, value, "a finite number")
    return number


@dataclass(frozen=True)
class SurfacePatch:
    """A rectangle of the table top with its own contact properties, flush with the surface.

    Attributes:
        name: Name (for logs and viewers).
        center: Centre (x, y) in the world [m].
        size: Side lengths (x, y) [m].
        stiffness: Contact stiffness the probe feels [N/m], > 0.
        damping: Contact damping [N s/m] (default :func:`default_damping`).
        lateral_friction: Coulomb friction coefficient (default: the table's).
    """

    name: str
    center: tuple[float, float]
    size: tuple[float, float]
    stiffness: float
    damping: float | None = None
    lateral_friction: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "center", _pair(f"patch {self.name}.center", self.center, positive=False)
        )
        object.__setattr__(self, "size", _pair(f"patch {self.name}.size", self.size, positive=True))
        check_positive(f"patch {self.name}.stiffness", self.stiffness)
        if self.damping is not None:
            check_nonnegative(f"patch {self.name}.damping", self.damping)
        if self.lateral_friction is not None:
            check_nonnegative(f"patch {self.name}.lateral_friction", self.lateral_friction)

    def contains(self, x: float, y: float) -> bool:
        """Whether (x, y) [m] lies on the patch (borders included)."""
        return (
            abs(x - self.center[0]) <= 0.5 * self.size[0]
            and abs(y - self.center[1]) <= 0.5 * self.size[1]
        )


@dataclass(frozen=True)
class Table:
    """A rigid box in front of the robot whose top surface is the environment.

    The contact stiffness is that of PyBullet's soft contact at a single contact point,
    which is what a spherical probe makes: the probe feels ``stiffness`` (tests measure it).

    Attributes:
        height: Height of the top surface [m].
        center: Centre (x, y) of the top [m].
        size: Side lengths (x, y) of the top [m].
        thickness: Box thickness [m].
        stiffness: Contact stiffness [N/m], > 0.
        damping: Contact damping [N s/m] (default :func:`default_damping`).
        lateral_friction: Coulomb friction coefficient, >= 0.
        patches: Flush patches of other properties; they must lie on the top and not overlap.
    """

    height: float = 0.3
    center: tuple[float, float] = (0.5, 0.0)
    size: tuple[float, float] = (0.6, 0.8)
    thickness: float = 0.05
    stiffness: float = 5e4
    damping: float | None = None
    lateral_friction: float = 0.5
    patches: tuple[SurfacePatch, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        _finite("table.height", self.height)
        object.__setattr__(self, "center", _pair("table.center", self.center, positive=False))
        object.__setattr__(self, "size", _pair("table.size", self.size, positive=True))
        check_positive("table.thickness", self.thickness)
        check_positive("table.stiffness", self.stiffness)
        if self.damping is not None:
            check_nonnegative("table.damping", self.damping)
        check_nonnegative("table.lateral_friction", self.lateral_friction)
        object.__setattr__(self, "patches", tuple(self.patches))
        low_x, high_x = self.center[0] - 0.5 * self.size[0], self.center[0] + 0.5 * self.size[0]
        low_y, high_y = self.center[1] - 0.5 * self.size[1], self.center[1] + 0.5 * self.size[1]
        for patch in self.patches:
            half_x, half_y = 0.5 * patch.size[0], 0.5 * patch.size[1]
            x, y = patch.center
            if (
                x - half_x < low_x - 1e-12
                or x + half_x > high_x + 1e-12
                or y - half_y < low_y - 1e-12
                or y + half_y > high_y + 1e-12
            ):
                raise InvalidParameterError(
                    f"patch {patch.name}",
                    {"center": patch.center, "size": patch.size},
                    f"a rectangle on the table top x in [{low_x:g}, {high_x:g}], "
                    f"y in [{low_y:g}, {high_y:g}]",
                )
        for i, first in enumerate(self.patches):
            for second in self.patches[i + 1 :]:
                if all(
                    abs(first.center[a] - second.center[a])
                    < 0.5 * (first.size[a] + second.size[a]) - 1e-9  # sharing an edge is fine
                    for a in (0, 1)
                ):
                    raise InvalidParameterError(
                        f"patch {second.name}", second.center, f"no overlap with patch {first.name}"
                    )

    def properties_at(self, x: float, y: float) -> tuple[float, float, float]:
        """(stiffness [N/m], damping [N s/m], lateral friction) of the surface at (x, y)."""
        for patch in self.patches:
            if patch.contains(x, y):
                damping = (
                    patch.damping if patch.damping is not None else default_damping(patch.stiffness)
                )
                friction = (
                    patch.lateral_friction
                    if patch.lateral_friction is not None
                    else self.lateral_friction
                )
                return patch.stiffness, damping, friction
        damping = self.damping if self.damping is not None else default_damping(self.stiffness)
        return self.stiffness, damping, self.lateral_friction

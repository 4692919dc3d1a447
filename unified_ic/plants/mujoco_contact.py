r"""How MuJoCo's soft contact is set to realise the table's stiffness, damping and friction.

MuJoCo solves an active contact as a soft constraint (its documentation, chapter
"Computation"): with the constraint's regulariser :math:`R`, reference acceleration
:math:`a_{ref}` and the acceleration :math:`a` the forces produce,

.. math::  R f = a_{ref} - a, \qquad a_{ref} = -B v - K d\, r, \qquad
           R = \frac{1 - d}{d} A,

where :math:`r` is the signed distance (negative: penetration), :math:`v` its rate,
:math:`d` the impedance (``solimp``; constant here: ``d0 = d_width = d``), and :math:`A`
MuJoCo's approximation of the constraint's inverse inertia (``efc_diagA``): for a body on
the static table the body's ``body_invweight0``, a constant of the model. A direct
``solref = (-S, -D)`` gives :math:`K = S / d^2` and :math:`B = D / d`, so that

.. math::  f = -\frac{S\, r + D\, v}{(1 - d) A} - \frac{d}{(1 - d) A}\, a :

a spring :math:`k = S / ((1-d) A)`, a damper :math:`c = D / ((1-d) A)` and an added mass
:math:`d / ((1-d) A)`. The table's :math:`k` and :math:`c` are realised exactly by
:math:`S = k (1-d) A` and :math:`D = c (1-d) A`, with a small :math:`d` so that the added
mass is negligible (0.0156 kg at the Panda's probe with the default 0.01).

Friction uses the elliptic cone (the normal stiffness does not depend on the friction
coefficient, as it does with pyramidal cones): its rows have :math:`K = 0`, the regulariser
:math:`R / \text{impratio}`, and :math:`B_f = D_f / d` from ``solreffriction = (0, -D_f)``.
Sticking is then a damper :math:`B_f\, \text{impratio}\, d / ((1-d) A)` with an added mass
:math:`\text{impratio}\, d / ((1-d) A)`: a large ``impratio`` makes it stiff, and
:math:`B_f = 1 / \Delta t` makes the step's velocity correction dead-beat (a larger
:math:`B_f` overshoots: the reference acceleration uses the velocity at the start of the
step). What remains is a creep of :math:`f_t / c_t`.
"""

from __future__ import annotations

from dataclasses import dataclass

from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import FloatArray, check_nonnegative, check_positive

__all__ = [
    "DEFAULT_CONTACT_IMPEDANCE",
    "DEFAULT_IMPRATIO",
    "IMPEDANCE_RANGE",
    "ContactRealisation",
    "check_contact_impedance",
    "direct_solref",
    "friction_solref",
    "solimp",
]

#: The contact impedance :math:`d` of the table (small: a negligible added mass).
DEFAULT_CONTACT_IMPEDANCE = 0.01
#: MuJoCo's ``impratio``: the friction rows' regulariser is the normal row's over it.
DEFAULT_IMPRATIO = 1e5
#: MuJoCo's largest impedance (``mjMAXIMP``) and its smallest (``mjMINIMP``).
IMPEDANCE_RANGE = (1e-4, 0.9999)


def check_contact_impedance(value: float) -> float:
    """``value`` as a contact impedance within MuJoCo's range."""
    low, high = IMPEDANCE_RANGE
    number = float(value)
    if not low <= number <= high:
        raise InvalidParameterError(
            "contact_impedance", value, f"{low:g} <= contact_impedance <= {high:g}"
        )
    return number


def direct_solref(
    stiffness: float, damping: float, inverse_weight: FloatArray | float, impedance: float
) -> tuple[FloatArray | float, FloatArray | float]:
    r"""The direct ``solref`` :math:`(-S, -D) = -(k, c)\,(1 - d) A` that realises the
    stiffness :math:`k` [N/m] and damping :math:`c` [N s/m] on bodies of inverse weight
    :math:`A` [1/kg] (a number or an array: one per contact pair) at impedance :math:`d`."""
    scale = (1.0 - impedance) * inverse_weight
    return -stiffness * scale, -damping * scale


def solimp(impedance: float) -> tuple[float, float, float, float, float]:
    """``solimp`` of the constant impedance :math:`d`."""
    return (impedance, impedance, 0.001, 0.5, 2.0)


def friction_solref(impedance: float, dt: float) -> tuple[float, float]:
    r"""The friction rows' direct ``solref`` :math:`(0, -D_f)` with :math:`B_f = D_f / d =
    1/\Delta t` (``solreffriction``)."""
    return (0.0, -impedance / dt)


@dataclass(frozen=True)
class ContactRealisation:
    """MuJoCo's parameters for a contact of stiffness ``stiffness`` [N/m], damping
    ``damping`` [N s/m] and Coulomb ``friction`` on a body of inverse weight
    ``inverse_weight`` [1/kg] (its ``body_invweight0``), and what the contact then is.

    Attributes:
        stiffness, damping, friction: The contact as specified.
        inverse_weight: :math:`A` [1/kg].
        impedance: :math:`d` (``solimp``'s constant impedance).
        impratio: MuJoCo's ``impratio`` of the model.
        dt: The time step [s] (sets the friction rows' dead-beat damping).
    """

    stiffness: float
    damping: float
    friction: float
    inverse_weight: float
    impedance: float = DEFAULT_CONTACT_IMPEDANCE
    impratio: float = DEFAULT_IMPRATIO
    dt: float = 1e-3

    def __post_init__(self) -> None:
        check_positive("stiffness", self.stiffness)
        check_nonnegative("damping", self.damping)
        check_nonnegative("friction", self.friction)
        check_positive("inverse_weight", self.inverse_weight)
        check_contact_impedance(self.impedance)
        check_positive("impratio", self.impratio)
        check_positive("dt", self.dt)

    @property
    def _scale(self) -> float:
        return (1.0 - self.impedance) * self.inverse_weight

    @property
    def solref(self) -> tuple[float, float]:
        """The direct ``solref`` :math:`(-S, -D)` (:func:`direct_solref`)."""
        spring, damper = direct_solref(
            self.stiffness, self.damping, self.inverse_weight, self.impedance
        )
        return float(spring), float(damper)

    @property
    def solimp(self) -> tuple[float, float, float, float, float]:
        """``solimp``: the constant impedance :math:`d`."""
        return solimp(self.impedance)

    @property
    def solreffriction(self) -> tuple[float, float]:
        """The friction rows' ``solref`` (:func:`friction_solref`)."""
        return friction_solref(self.impedance, self.dt)

    @property
    def added_mass(self) -> float:
        """The normal direction's added contact mass :math:`1/R` [kg]."""
        return self.impedance / self._scale

    @property
    def friction_damping(self) -> float:
        """The damping [N s/m] of a sticking contact (its creep speed is the tangential force
        over it)."""
        return self.impratio * self.added_mass / self.dt

    @property
    def friction_mass(self) -> float:
        """The added mass [kg] of a sticking contact's tangential directions."""
        return self.impratio * self.added_mass

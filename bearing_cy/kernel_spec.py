"""The typed contract between a :class:`~bearing_cy.scenario.Scenario` and the compiled
:class:`~bearing_cy._model.Kernel`: frozen dataclasses of SI numbers, every field required.

:meth:`Scenario.kernel_params <bearing_cy.scenario.Scenario.kernel_params>` builds a
:class:`KernelSpec` (it has validated everything); the Kernel copies it into its C struct and
keeps it as ``Kernel.spec``. A changed copy is :func:`dataclasses.replace`'s.

Examples
--------
>>> from dataclasses import replace
>>> from bearing_cy import Scenario
>>> spec = Scenario().kernel_params()
>>> spec.nb, spec.coupling, spec.balls, spec.film_in is None
(8, 'dry', 'dynamic', True)
>>> replace(spec, omega_c=0.0).omega_c
0.0
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["KernelSpec", "FilmSpec", "DefectWindow", "SlipSpec", "COUPLINGS", "PROFILES"]

#: the kernel's contact couplings: dry Hertz, the film element, the paper's eq. 17
COUPLINGS = ("dry", "series", "paper")
#: the defect profiles: the paper's rectangle, the ball's path over the gap
PROFILES = ("step", "path")


@dataclass(frozen=True)
class FilmSpec:
    """One contact's film (bearing_cy.lubrication): the regressions' factors ``lam1``,
    ``kl1``, ``kc1``, ``c1`` and the central film's ``hc1`` (m N^0.067); ``frozen`` with the
    constants ``k_const`` (N/m) and ``c_const`` (N s/m), 0 when not frozen; ``q_reg`` (N), the
    load the element adds to take its coefficients; ``law`` ("central_film" or "regression")
    of the film element and ``z0`` (m), its zero for the regression and the frozen laws."""
    lam1: float
    kl1: float
    kc1: float
    c1: float
    frozen: bool
    k_const: float
    c_const: float
    q_reg: float
    law: str
    hc1: float
    z0: float


@dataclass(frozen=True)
class DefectWindow:
    """One defect window of the kernel (a ball defect has two, at its outer and inner
    contact): ``race`` ("inner" or "outer"), centre ``angle`` at t = 0 and ``half_angle``
    (rad), peak extra deflection ``psi`` and ``depth`` (m), race radius ``R`` at the contact
    (m), ``source`` (the scenario's defect); ``kind`` "race" or "ball", with ``ball`` (the
    pitted ball, -1 on a race) and ``rho`` (its spin per radian of orbit, 0 on a race)."""
    race: str
    angle: float
    half_angle: float
    psi: float
    depth: float
    R: float
    source: int
    kind: str
    ball: int
    rho: float


@dataclass(frozen=True)
class SlipSpec:
    """The ball angles' slip (MODEL.md D13, bearing_cy.kinematics): ``on``; the mean cage
    speed ``omega`` (rad/s); the cage wander ``cage`` (3 rows: amplitudes rad, frequencies
    rad/s, phases rad); the pockets' shared frequencies ``pocket_w`` (rad/s) and each ball's
    sine and cosine amplitudes ``pocket_A``, ``pocket_B`` (rad, nb x len(pocket_w), flat)."""
    on: bool
    omega: float
    cage: tuple
    pocket_w: tuple
    pocket_A: tuple
    pocket_B: tuple

    def __post_init__(self):
        # frozen all the way down: the lists of bearing_cy.kinematics as tuples
        for name in ("cage", "pocket_w", "pocket_A", "pocket_B"):
            v = getattr(self, name)
            object.__setattr__(self, name, tuple(tuple(x) if isinstance(x, (list, tuple))
                                                 else x for x in v))


@dataclass(frozen=True)
class KernelSpec:
    """Every parameter of the compiled model (SI units).

    Masses ``Ms``, ``Mh``, ``Mb`` (kg); shaft support ``Ks`` (N/m), ``Cs`` (N s/m); housing
    ground ``Kh``, ``Ch`` (0 when hanging); Hertz constants ``K_in``, ``K_out`` (N/m^1.5);
    diametral clearance ``Pd`` (m); radial load ``Fr``, weights ``g_shaft``, ``g_ball`` and the
    centrifugal force ``f_centrifugal`` (N); unbalance ``unb_force`` (N) and ``unb_phase``
    (rad); speeds ``omega_s``, ``omega_c`` (rad/s) and the cage angle ``theta0`` (rad); the
    contact damping D = c x^p: ``cdry_in``, ``cdry_out``, ``pdry``, and ``dtangent`` (the
    tangent law: D = beta dF/d delta on film contacts); ``coupling`` (:data:`COUPLINGS`),
    ``profile`` (:data:`PROFILES`), ``balls`` ("dynamic" or "quasistatic", the reduced
    model), the ball radius ``rb`` (m), the ``defects`` windows, the ``slip`` and the films
    ``film_in``, ``film_out`` (None when dry).
    """
    nb: int
    Ms: float
    Mh: float
    Mb: float
    Ks: float
    Cs: float
    Kh: float
    Ch: float
    K_in: float
    K_out: float
    Pd: float
    Fr: float
    g_shaft: float
    g_ball: float
    f_centrifugal: float
    unb_force: float
    unb_phase: float
    omega_s: float
    omega_c: float
    theta0: float
    cdry_in: float
    cdry_out: float
    pdry: float
    dtangent: bool
    coupling: str
    profile: str
    balls: str
    rb: float
    defects: tuple
    slip: SlipSpec
    film_in: FilmSpec | None
    film_out: FilmSpec | None

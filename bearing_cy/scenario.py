"""Scenario: bearing, rig, operating point, lubrication, defects and modelling options.

This is the one place where user input is validated (types first, then values); the compiled
kernels trust what comes out of :meth:`Scenario.kernel_params`. SI units throughout.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields, replace

from . import hertz, lubrication
from .defects import Defect
from .kernel_spec import DefectWindow, FilmSpec, KernelSpec, SlipSpec
from .geometry import Bearing, preset
from .kinematics import MEAN_SHARE, Kinematics
from .plumbing.validate import (check_bool, check_choice, check_real, reject_unknown_fields,
                                unknown_name_message)
from .static import equilibrium, load_distribution
from .units import ALIASES, G, UNIT_NAMES, rpm_of, to_si

SPEED_MAX = 1e4     # rad/s: the fastest shaft accepted (95,493 rpm)
#: rig presets of ``Scenario.from_units(rig=NAME, ...)``: NAME -> (builder, its parameter
#: names); filled by :mod:`bearing_cy.rigs` (imported with the package), so that this module
#: does not import the rigs, which import it
RIG_PRESETS = {}


@reject_unknown_fields
@dataclass(frozen=True)
class Rig:
    """Shaft, housing and load path of the test rig (Shah & Patel 2019, §2 and Table 1).

    Parameters
    ----------
    M_s : float
        Shaft + inner ring mass, kg.
    M_h : float
        Housing + outer ring mass, kg.
    m_hanger : float
        Hanger mass, kg (hangs from the housing).
    K_s : float
        Cantilever shaft stiffness, N/m (paper's FEA: 2.638e4 N/mm).
    K_h : float
        Housing stiffness to ground, N/m (paper's FEA: 2.42e7 N/mm). Used only with
        ``Options(housing="grounded")`` (MODEL.md D1).
    loss_factor : float
        Structural loss factor eta of steel for C = eta K / omega (Genta, eq. 18), 2e-4 ... 1e-3.

    Examples
    --------
    >>> from bearing_cy import Rig, Scenario
    >>> Cs, _ = Scenario(rig=Rig(loss_factor=6e-4)).structural_damping()
    >>> round(Cs / 1e3, 3)          # N s/mm at 1500 rpm
    0.101
    """

    M_s: float = 1.79
    M_h: float = 1.82
    m_hanger: float = 0.5
    K_s: float = 2.638e7
    K_h: float = 2.42e10
    loss_factor: float = 6e-4

    def __post_init__(self):
        for nm, unit, lo, hi in (("M_s", "kg", 1e-3, 1e4), ("M_h", "kg", 1e-3, 1e4),
                                 ("m_hanger", "kg", 0.0, 1e4), ("K_s", "N/m", 1e3, 1e13),
                                 ("K_h", "N/m", 1e3, 1e14), ("loss_factor", "", 0.0, 0.1)):
            check_real(f"rig.{nm}", getattr(self, nm), unit, lo, hi)


@reject_unknown_fields
@dataclass(frozen=True)
class Lubricant:
    """Lubricant and surface data for the EHL film (MODEL.md §5-6; defaults: lithium NLGI-3
    grease, the paper gives none).

    Parameters
    ----------
    eta0 : float
        Dynamic viscosity at ambient pressure, Pa s.
    alpha_p : float
        Pressure-viscosity coefficient, 1/Pa.
    sigma_race, sigma_ball : float
        RMS roughness, m.
    K_d : float
        Deformation constant of the film regressions.
    gamma_s : float
        Surface-pattern parameter.
    k_ehl, c_ehl : float, tuple of two floats, or None
        Override the film stiffness (N/m) and damping (N s/m), one value for both contacts or
        (inner, outer). Overridden values are constants (not load dependent).
    k_ehl_scale, c_ehl_scale : float
        Factors on the film's stiffness and damping (default 1). ``c_ehl_scale`` multiplies the
        reconstructed c_EHL(Q) (MODEL.md §6, confidence [L]). ``k_ehl_scale`` multiplies the
        film element's stiffness at every load: with the default central-film law
        (``Options(film_stiffness="central_film")``) the film is h_c / k_ehl_scale thick, so
        its tangent is k_ehl_scale times -dh_c/dP and its zero stays consistent; with
        ``film_stiffness="regression"`` it multiplies k_EHL(Q). They state the model's
        uncertainty (a sensitivity study uses 0.5 and 2); they do not touch overrides.
    q_reg : float
        Regularising load of the film element, N (default 0.5 N, range [1e-3, 100]): the film
        element takes its thickness h_c and its damping c_EHL at the contact's force plus
        q_reg, so that both stay finite as a contact unloads: an unloaded film is h_c(q_reg)
        thick (0.82 / 1.00 um inner / outer, ``shah2019``) and relaxes to it with the time
        constant c_EHL(q_reg) (-dh_c/dP)(q_reg) (1.5 / 0.9 us). At a loaded contact it moves
        h_c by 0.067 q_reg / Q (0.02 % at 160 N) and c_EHL by about 1.2 q_reg / Q: see
        docs/model.md §5.

    Examples
    --------
    >>> from bearing_cy import Lubricant, Scenario
    >>> f = Scenario(lubricated=True, lubricant=Lubricant(eta0=0.05)).film_summary()
    >>> f["h_min_in"] < Scenario(lubricated=True).film_summary()["h_min_in"]
    True
    """

    eta0: float = 0.1
    alpha_p: float = 2.0e-8
    sigma_race: float = 0.10e-6
    sigma_ball: float = 0.05e-6
    K_d: float = 1.2e-4
    gamma_s: float = 1.0
    k_ehl: object = None
    c_ehl: object = None
    k_ehl_scale: float = 1.0
    c_ehl_scale: float = 1.0
    q_reg: float = 0.5

    def __post_init__(self):
        check_real("lubricant.eta0", self.eta0, "Pa s", 1e-4, 100.0)
        check_real("lubricant.q_reg", self.q_reg, "N", 1e-3, 100.0)
        check_real("lubricant.k_ehl_scale", self.k_ehl_scale, "", 1e-3, 1e3)
        check_real("lubricant.c_ehl_scale", self.c_ehl_scale, "", 0.0, 1e3)
        check_real("lubricant.alpha_p", self.alpha_p, "1/Pa", 1e-9, 1e-7)
        check_real("lubricant.sigma_race", self.sigma_race, "m", 1e-9, 1e-5)
        check_real("lubricant.sigma_ball", self.sigma_ball, "m", 0.0, 1e-5)
        check_real("lubricant.K_d", self.K_d, "", 1e-8, 1.0)
        check_real("lubricant.gamma_s", self.gamma_s, "", 1e-3, 1e3)
        for nm, unit in (("k_ehl", "N/m"), ("c_ehl", "N s/m")):
            v = getattr(self, nm)
            if v is None:
                continue
            vals = tuple(v) if isinstance(v, (tuple, list)) else (v, v)
            if len(vals) != 2:
                raise ValueError(f"lubricant.{nm} ({unit}): give one value or (inner, outer)")
            for x in vals:
                check_real(f"lubricant.{nm}", x, unit, 0.0, 1e13)
            object.__setattr__(self, nm, tuple(float(x) for x in vals))

    @property
    def sigma(self) -> float:
        """Composite roughness (sigma_race^2 + sigma_ball^2)^1/2, m."""
        return math.hypot(self.sigma_race, self.sigma_ball)


HOUSINGS = ("hanging", "grounded")
DRY_LAWS = ("tangent", "sqrt", "hunt_crossley", "none")
FILM_COUPLINGS = ("series", "paper")
FILM_STIFFNESS = ("central_film", "regression")
EHL_MODES = ("instantaneous", "frozen")
DEFECT_PROFILES = ("path", "step")
HANGERS = ("force", "rigid")
RIG_DAMPING = ("paper", "modal")
BALLS = ("dynamic", "quasistatic")
QUASISTATIC_DAMPING = ("tangent", "none")   # the D4 laws the reduced model takes exactly


def option(default, kind, *, help, choices=None, unit="", flags=None, cli_default=...,
           metavar=None):
    """A field of :class:`Options` with its metadata: ``kind`` (str, bool, int or float: the
    sweep table's column type), ``choices``, ``unit``, ``help`` (the command line's text),
    ``flags`` (default ``--name-with-dashes``) and ``cli_default`` (the command line's default
    when it is not the field's: None where a flag given must be told from one not given)."""
    meta = {"kind": kind, "choices": tuple(choices) if choices else None, "unit": unit,
            "help": help, "flags": flags, "metavar": metavar,
            "cli_default": default if cli_default is ... else cli_default}
    return field(default=default, metadata=meta)


@reject_unknown_fields
@dataclass(frozen=True)
class Options:
    """Modelling decisions where the paper is wrong or silent (MODEL.md §10).

    Parameters
    ----------
    housing : {"hanging", "grounded"}
        D1. "hanging" (default): the housing is carried by the bearing only. "grounded": the
        printed model, the housing tied to ground by K_h: K_h takes the load (the housing moves
        0.01 um), the 5 um clearance never closes and the balls carry only their own weight.
    weights : bool
        D3. Add the housing and hanger weights to the radial load, and gravity on shaft and balls
        (default True). The shaft weight goes straight into its support, not through the bearing.
    dry_damping : {"tangent", "sqrt", "hunt_crossley", "none"}
        D4, dry contacts. "tangent" (default): c = beta * 1.5 K delta^1/2, damping proportional
        to the Hertz tangent stiffness, beta in s (Kraemer 1993, rolling bearings: beta =
        0.25e-5 ... 2.5e-5 s; default 1e-5 s). "sqrt": c = value * delta^1/2 (value in
        N s/m^1.5). "hunt_crossley": F = K delta^1.5 (1 + 1.5 alpha delta'), alpha = value in s/m.
        All vanish as delta -> 0, so the force is continuous at contact onset.
    dry_damping_value : float or None
        The law's coefficient; None picks the default above (tangent: 1e-5 s; sqrt: the tangent
        default converted; hunt_crossley: 0.2 s/m, steel, Hunt & Crossley 1975 range 0.08-0.32).
        On lubricated contacts with the film element the same law acts across the whole
        approach ("tangent": beta times the series tangent K_H' k_EHL / (K_H' + k_EHL)): it
        stands for the measured bearing damping, which lubrication hardly changes (MODEL.md D4).
    film_coupling : {"series", "paper"}
        D5. "series" (default): the film element, the Hertz spring in series with k_EHL in
        parallel with c_EHL, one film-force state P per contact (its compression z(P), MODEL.md
        §6): c_EHL damps the film compression only. "paper": the printed sum (K_H + k_EHL) delta^1.5 in N-mm
        units, with c_EHL across the approach.
    film_stiffness : {"central_film", "regression"}
        The film element's elastic law (MODEL.md §6, "the film's zero"; film element only).
        "central_film" (default): the film separates the surfaces by Hamrock and Dowson's
        central film, a contact carrying P has the approach delta = (P/K_H)^(2/3) -
        h_c(P + q_reg), and the element's compliance is the tangent -dh_c/dP, consistent with
        that zero. "regression": the reconstructed k_EHL(Q) regression of Sarangi et al. as the
        tangent (about half as stiff at these loads), z(P) = z0 + int dF / k_EHL(F + q_reg),
        anchored on the central film at the dry static Q_max (a sensitivity choice).
    ehl : {"instantaneous", "frozen"}
        D5. Film stiffness and damping follow each contact's load (default), or are frozen at the
        static Q_max values (the film's zero still the central film at Q_max).
    centrifugal : bool
        D7. Centrifugal force m_b omega_c^2 D / 2 on each ball (default True: at 1500 rpm it
        is 0.377 N, 8.6 times a ball's weight, so a caged ball in the unloaded zone rides the
        outer race). False is the paper's choice (the unloaded balls then rattle across the
        clearance under their weight).
    defect_profile : {"path", "step"}
        D11. "path" (default): the ball's contact point follows the gap; psi rises from 0 with
        zero slope at the leading edge, peaks at the centre (where the ball strikes the trailing
        edge, an event of kind 0) and falls back to 0 at the trailing edge. "step": the paper's
        rectangle, the full psi from edge to edge.
    hanger : {"force", "rigid"}
        D10. "force" (default): the hanger and weights are a pure force on the housing. "rigid":
        they are fixed to the housing and move with it: their mass (m_hanger + load / g) is added
        to M_h (the shaft-and-housing mode falls from 430 Hz to 204 / 160 / 136 Hz at 12 / 22 /
        32 kg).
    rig_damping : {"paper", "modal"}
        D12. "paper" (default): C = eta K / omega_s (Genta, eq. 18), which falls as 1/speed.
        "modal": a damping ratio ``zeta`` independent of speed for the rig's own modes: the
        shaft support gets C_s = 2 zeta sqrt(K_s (M_s + M_h)) (the shaft-and-housing mode on
        the cantilever; with the grounded housing C_s = 2 zeta sqrt(K_s M_s) and
        C_h = 2 zeta sqrt(K_h M_h), each body on its own support). The housing-on-bearing mode
        takes its damping from the contacts (D4), not from this option.
    zeta : float
        Modal damping ratio for ``rig_damping="modal"`` (default 0.02, range [0, 0.5]; assembled
        rigs show 0.01-0.05). Ignored with ``rig_damping="paper"``.
    balls : {"dynamic", "quasistatic"}
        "dynamic" (default, the full model): every ball has its mass and its radial state, so
        impact-force peaks and the ball modes (27-29 kHz) are resolved; use it for impact
        studies. "quasistatic": the reduced model of docs/model.md §5b, each ball massless,
        placed by the balance of its two contacts, so the state is the shaft and the housing
        (the films at rest when lubricated), about 3x cheaper under CVODE. It keeps the rings'
        modes and the in-band excitation but not the balls' own dynamics (their flights across
        the clearance, their impacts in the defect): on the paper's grid its 1-3x fault lines
        are a median 0.42 % (worst 29 %, at no load and on 1-1.5 mm outer defects; within 1 %
        on 39 of 72 cases) from the full model's (docs/performance.md, bench/validity.py). Use it for trends, screening sweeps and datasets, not
        where a percent matters; it
        needs ``dry_damping`` "tangent" or "none" and, lubricated, the film element.
    slip : float
        D13, a fraction in [0, 0.05] (default 0.01, the measured level). The cage runs at
        omega_c (1 - 0.3 slip) on average (CWRU: lines a few tenths of a per cent low) with a
        slow, smooth random wander of its speed, and each ball wanders smoothly in its pocket
        (bounded by the pocket clearance), scaled so that the spacing of the impacts jitters by
        about ``slip`` (std / mean; Randall & Antoni 2001: 1-2 %, a CWRU outer-race record:
        1.04 %): :mod:`bearing_cy.kinematics`. 0: the paper's prescribed
        kinematics, theta_i = theta_0 + omega_c t + 2 pi i / N_b, exactly.
    seed : int
        D13: the seed of the slip's random wander (default 0; [0, 2^32 - 1]): a run is
        reproducible from it. Ignored with ``slip = 0``.

    Examples
    --------
    >>> from bearing_cy import Options, Scenario
    >>> s = Scenario(options=Options(weights=False, dry_damping="none"))
    >>> round(s.radial_load, 2)      # 22 kg only
    215.75
    """

    # each field's metadata (:func:`option`) is what the command line, the sweep table and
    # the study read: one definition of each option
    housing: str = option("hanging", str, choices=HOUSINGS,
                          help="hanging: carried by the bearing; grounded: the printed model")
    weights: bool = option(True, bool, help="the housing and hanger weights and gravity")
    dry_damping: str = option("tangent", str, choices=DRY_LAWS,
                              help="dry contact damping law")
    dry_damping_value: object = option(
        None, float, unit="the law's SI unit", flags=("--dry-damping-value", "--damping-value"),
        help="dry damping coefficient in the law's SI unit (default: the law's, tangent 1e-5 s; "
             "bearing_cy.Options)")
    film_coupling: str = option("series", str, choices=FILM_COUPLINGS,
                                help="series: the film element, Hertz in series with k_EHL || "
                                     "c_EHL; paper: eq. 17 as printed")
    film_stiffness: str = option(
        "central_film", str, choices=FILM_STIFFNESS,
        help="the film element's law: central_film, the film separates the surfaces by "
             "Hamrock-Dowson's central film and its tangent is -dh_c/dP; regression: the "
             "reconstructed k_EHL regression as its tangent")
    ehl: str = option("instantaneous", str, choices=EHL_MODES,
                      help="film coefficients follow each contact's load, or frozen at the "
                           "static Q_max")
    centrifugal: bool = option(True, bool, help="centrifugal force on the balls (off: the "
                                                "paper's choice)")
    defect_profile: str = option("path", str, choices=DEFECT_PROFILES,
                                 help="path: the ball's path over the gap, with the strike on "
                                      "the trailing edge; step: the paper's rectangle")
    hanger: str = option("force", str, choices=HANGERS,
                         help="force: the load is a pure force; rigid: hanger and weights move "
                              "with the housing (their mass is added to it)")
    rig_damping: str = option("paper", str, choices=RIG_DAMPING,
                              help="paper: C = eta K / omega; modal: a damping ratio --zeta for "
                                   "the shaft-and-housing mode, whatever the speed")
    zeta: float = option(0.02, float, cli_default=None,
                         help="modal damping ratio with --rig-damping modal (default 0.02)")
    balls: str = option("dynamic", str, choices=BALLS,
                        help="dynamic: every ball with its mass and state (impact studies); "
                             "quasistatic: the reduced model, balls placed by their contacts' "
                             "balance, several times faster, for spectra and sweeps "
                             "(docs/model.md §5b)")
    slip: float = option(0.01, float, unit="fraction", metavar="FRACTION",
                         help="cage slip and ball wander, a fraction: the impacts' spacing "
                              "jitters by about this much (std / mean; 0: the paper's rigid "
                              "kinematics; range [0, 0.05], the measured level; MODEL.md D13)")
    seed: int = option(0, int, help="seed of the slip's random wander, [0, 2^32 - 1]")

    def __post_init__(self):
        for f in fields(self):          # the choices and the flags, from the fields' metadata
            if f.metadata["choices"]:
                check_choice(f"options.{f.name}", getattr(self, f.name), f.metadata["choices"])
            elif f.metadata["kind"] is bool:
                check_bool(f"options.{f.name}", getattr(self, f.name))
        if self.dry_damping_value is not None:
            check_real("options.dry_damping_value", self.dry_damping_value,
                       {"tangent": "s", "sqrt": "N s/m^1.5", "hunt_crossley": "s/m",
                        "none": ""}[self.dry_damping], 0.0, 1e12)
        check_real("options.zeta", self.zeta, "", 0.0, 0.5)
        check_real("options.slip", self.slip, "fraction of the cage speed", 0.0, 0.05)
        import numpy as np
        if (isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer))
                or not 0 <= self.seed < 2 ** 32):
            raise ValueError(f"options.seed (slip's random seed) = {self.seed!r}: an integer, "
                             f"accepted range [0, 4294967295]")
        if self.balls == "quasistatic" and self.dry_damping not in QUASISTATIC_DAMPING:
            raise ValueError(f"options.balls = 'quasistatic' needs options.dry_damping in "
                             f"{QUASISTATIC_DAMPING} (the same damping ratio on both contacts of "
                             f"a ball, docs/model.md §5b), got {self.dry_damping!r}")


@reject_unknown_fields
@dataclass(frozen=True)
class Scenario:
    """One simulation case. The defaults are the paper's default case: SKF BB1B420206
    (``shah2019``), 1500 rpm, 22 kg applied load, dry, an outer-race defect 0.5 mm wide and
    0.1 mm deep at the load-zone centre.

    SI units. :meth:`from_units` builds one from the units people use (rpm, kg or N, mm,
    degrees); the fields of ``rig``, ``lubricant`` and ``options`` are listed under Other
    Parameters.

    Parameters
    ----------
    bearing : Bearing or str
        A :class:`~bearing_cy.geometry.Bearing` or a preset name (``shah2019``, ``skf6205``,
        ``skf6203``).
    rig : Rig
        Shaft, housing and load path of the test rig: masses, stiffnesses, loss factor
        (:class:`Rig`; fields ``rig.*`` below).
    speed : float
        Shaft speed omega_s, rad/s (0 < omega_s <= 1e4).
    load : float
        Applied radial load, N (>= 0), acting on the housing along -X.
    lubricated : bool
        EHL film on the contacts (default False: dry).
    lubricant : Lubricant
        Lubricant and surface data of the EHL film, used when ``lubricated``
        (:class:`Lubricant`; fields ``lubricant.*`` below).
    defects : sequence of Defect
        Zero or more race defects (at most 8).
    unbalance : float
        Shaft unbalance m e, kg m; the force m e omega_s^2 cos(omega_s t + phase) acts on the
        shaft along X. Default 0.
    unbalance_phase : float
        rad.
    theta0 : float
        Cage angle at t = 0, rad (ball 0 at theta0).
    options : Options
        The modelling decisions where the paper is wrong or silent: housing, weights, dry
        damping law, film coupling, EHL coefficients, centrifugal force (:class:`Options`;
        fields ``options.*`` below).

    Examples
    --------
    >>> from bearing_cy.scenario import Scenario
    >>> s = Scenario()
    >>> round(s.radial_load, 1)   # 22 kg + hanger + housing, N
    238.5
    >>> s.kernel().n
    20
    >>> s == Scenario.from_units(rpm=1500, load_kg=22, race="outer", width_mm=0.5, depth_mm=0.1)
    True
    """

    bearing: object = "shah2019"
    rig: Rig = field(default_factory=Rig)
    speed: float = 2 * math.pi * 25.0
    load: float = 22.0 * G
    lubricated: bool = False
    lubricant: Lubricant = field(default_factory=Lubricant)
    defects: tuple = (Defect(),)
    unbalance: float = 0.0
    unbalance_phase: float = 0.0
    theta0: float = 0.0
    options: Options = field(default_factory=Options)

    def __post_init__(self):
        b = self.bearing
        if isinstance(b, str):
            object.__setattr__(self, "bearing", preset(b))
        elif not isinstance(b, Bearing):
            raise TypeError(f"bearing must be a Bearing or a preset name, got {type(b).__name__}")
        for nm, cls in (("rig", Rig), ("lubricant", Lubricant), ("options", Options)):
            if not isinstance(getattr(self, nm), cls):
                raise TypeError(f"{nm} must be a {cls.__name__}, got "
                                f"{type(getattr(self, nm)).__name__}")
        check_real("speed", self.speed, "rad/s", 0.0, SPEED_MAX, lo_open=True)
        check_real("load", self.load, "N", 0.0, 1e6)
        check_bool("lubricated", self.lubricated)
        defects = self.defects
        if isinstance(defects, Defect):
            defects = (defects,)
        defects = tuple(defects)
        if len(defects) > 8:
            raise ValueError(f"defects: at most 8 defects per bearing, got {len(defects)}")
        for d in defects:
            if not isinstance(d, Defect):
                raise TypeError(f"defects must hold Defect objects, got {type(d).__name__}")
            d.check_fits(self.bearing)
        n_win = sum(2 if d.on_ball else 1 for d in defects)
        if n_win > 8:
            raise ValueError(f"defects: at most 8 defect windows per bearing (a ball defect "
                             f"takes two, one at each race), got {n_win}")
        object.__setattr__(self, "defects", defects)
        check_real("unbalance", self.unbalance, "kg m", 0.0, 10.0)
        check_real("unbalance_phase", self.unbalance_phase, "rad", -2 * math.pi, 2 * math.pi)
        check_real("theta0", self.theta0, "rad", -2 * math.pi, 2 * math.pi)
        if self.film_element:
            # the film element's rate is P' = (F - P) / (c_EHL dz/dP): it needs a damper and a
            # spring
            lub = self.lubricant
            if lub.c_ehl_scale <= 0.0:
                raise ValueError("lubricant.c_ehl_scale = 0 leaves the film element without "
                                 "damping (P' = (F - P) / (c_EHL dz/dP)); accepted range (0, 1000] with "
                                 "options.film_coupling = 'series'")
            for nm, unit in (("k_ehl", "N/m"), ("c_ehl", "N s/m")):
                v = getattr(lub, nm)
                if v is not None and min(v) <= 0.0:
                    raise ValueError(f"lubricant.{nm} ({unit}) = {v}: the film element needs "
                                     f"values > 0; accepted range (0, 1e+13] with "
                                     f"options.film_coupling = 'series'")
        if (self.options.balls == "quasistatic" and self.lubricated
                and self.options.film_coupling != "series"):
            raise ValueError(f"options.balls = 'quasistatic' needs options.film_coupling = "
                             f"'series' (the film element) on a lubricated scenario, got "
                             f"{self.options.film_coupling!r}")

    # ----- derived quantities -----------------------------------------------------------------
    def with_(self, **changes) -> "Scenario":
        """A validated copy with some fields changed."""
        return replace(self, **changes)

    @property
    def omega_c(self) -> float:
        """Cage speed, rad/s."""
        return self.bearing.cage_speed(self.speed)

    @property
    def radial_load(self) -> float:
        """Force on the housing along -X, N: the applied load plus, with weights on, the hanger
        and housing weights (MODEL.md D3)."""
        extra = (self.rig.m_hanger + self.rig.M_h) * G if self.options.weights else 0.0
        return self.load + extra

    @property
    def film_element(self) -> bool:
        """True when the contacts carry the film element (lubricated, ``film_coupling="series"``):
        the state then holds the film forces P_in, P_out of every ball (N; the compression is
        z = z(P), ``Result.film_compression``: docs/architecture.md)."""
        return self.lubricated and self.options.film_coupling == "series"

    @property
    def n_states(self) -> int:
        """Length of a Result's state vector (the full model's layout, whatever
        ``options.balls``): 2 (2 + N_b), plus 2 N_b film states with the film element
        (docs/architecture.md)."""
        nb = self.bearing.n_balls
        return 2 * (2 + nb) + (2 * nb if self.film_element else 0)

    @property
    def n_integrated(self) -> int:
        """Length of the state the integrators advance: :attr:`n_states`, or in the reduced
        model (``options.balls = "quasistatic"``) 4, the shaft and housing positions and
        velocities."""
        return 4 if self.options.balls == "quasistatic" else self.n_states

    @property
    def housing_mass(self) -> float:
        """Mass that moves with the housing, kg: M_h, plus the hanger and the applied load's
        mass (load / g) with ``Options(hanger="rigid")`` (MODEL.md D10)."""
        m = self.rig.M_h
        if self.options.hanger == "rigid":
            m += self.rig.m_hanger + self.load / G
        return m

    def frequencies(self) -> dict:
        """Characteristic frequencies of the model, Hz (``fr, ftf, bpfo, bpfi, bsf``): at the
        cage's mean speed omega_c (1 - s_m), s_m = 0.3 slip (MODEL.md D13,
        :mod:`bearing_cy.kinematics`), where the model's fault lines are.
        ``slip = 0``, or ``self.bearing.frequencies(self.speed)``: the kinematic values.

        A ball's spin is tied to its orbit (it rolls on the outer race), so BSF, FTF and BPFO
        all scale by (1 - s_m) and BPFI = N_b (f_s - FTF)."""
        f = self.bearing.frequencies(self.speed)
        s = MEAN_SHARE * self.options.slip
        if s > 0.0:
            ftf = f["ftf"] * (1.0 - s)
            f = {"fr": f["fr"], "ftf": ftf, "bpfo": f["bpfo"] * (1.0 - s),
                 "bpfi": self.bearing.n_balls * (f["fr"] - ftf), "bsf": f["bsf"] * (1.0 - s)}
        return f

    def contacts(self):
        """Exact Hertz contacts (inner, outer)."""
        return hertz.contact(self.bearing, "inner"), hertz.contact(self.bearing, "outer")

    def stiffness(self) -> dict:
        ci, co = self.contacts()
        return {"k_in": ci.K, "k_out": co.K, "k_combined": hertz.combined_stiffness(ci.K, co.K)}

    def films(self):
        """Film coefficients (inner, outer) of :mod:`bearing_cy.lubrication`."""
        lub = self.lubricant
        out = tuple(lubrication.film_coefficients(self.bearing, c, self.speed, lub.eta0,
                                                  lub.alpha_p, lub.sigma, lub.K_d, lub.gamma_s)
                    for c in self.contacts())
        ks, cs = lub.k_ehl_scale, lub.c_ehl_scale
        if ks != 1.0 or cs != 1.0:
            # the scales multiply the load-independent factors: k_EHL(Q), c_EHL(Q) scale exactly
            out = tuple(replace(fc, kl1=fc.kl1 * ks, kc1=fc.kc1 * ks, c1=fc.c1 * cs,
                                hc1=fc.hc1 / ks) for fc in out)
        return out

    def film_summary(self):
        """Film values at the most loaded ball (static Q_max), or None when dry.

        Keys ``q_max`` (N: the static Q_max of the lubricated model, its most loaded outer
        contact), ``h_c_*`` (m, Hamrock-Dowson's central film at q_max + q_reg: the film
        element's zero), ``h_min_*`` (m), ``lambda_*``, ``k_film_*`` (N/m, the film element's
        tangent there, -dh_c/dP by default), ``k_ehl_*`` (N/m, the reconstructed regression,
        or the override), ``c_ehl_*`` (N s/m) and ``c_eff_*`` (N s/m) for * = in, out.
        ``c_eff = c_EHL (K_H' / (K_H' + k_film))^2`` is the damping the film element adds to
        its contact at frequencies well below (K_H' + k_film) / c_EHL, with K_H' =
        1.5 K^(2/3) Q^(1/3) the Hertz tangent at Q_max (MODEL.md §6).

        Examples
        --------
        >>> from bearing_cy import Scenario
        >>> f = Scenario(lubricated=True).film_summary()
        >>> 1 < f["c_eff_in"] < 20 and f["c_eff_in"] < 1e-3 * f["c_ehl_in"]
        True
        """
        if not self.lubricated:
            return None
        q = self.static_q_max()
        q_reg = self.lubricant.q_reg
        out = {"q_max": q}
        for tag, fc, con, k_over, c_over in zip(("in", "out"), self.films(), self.contacts(),
                                                *self._overrides()):
            out[f"h_c_{tag}"] = float(lubrication.h_c(fc, q + q_reg))
            out[f"h_min_{tag}"] = float(lubrication.h_min(fc, q))
            out[f"lambda_{tag}"] = float(lubrication.film_lambda(fc, q))
            k = float(k_over if k_over is not None else lubrication.k_ehl(fc, q))
            kf = k
            if k_over is None and self.options.film_stiffness == "central_film":
                kf = float(lubrication.k_central(fc, q + q_reg))
            c = float(c_over if c_over is not None else lubrication.c_ehl(fc, q))
            out[f"k_film_{tag}"] = kf
            out[f"k_ehl_{tag}"] = k
            out[f"c_ehl_{tag}"] = c
            kh = 1.5 * con.K ** (2.0 / 3.0) * q ** (1.0 / 3.0)
            out[f"c_eff_{tag}"] = c * (kh / (kh + kf)) ** 2 if kh + kf > 0 else 0.0
        return out

    def static_q_max(self, t=0.0) -> float:
        """Q_max (N) of this scenario's own static equilibrium at time ``t`` (its contact
        laws: the film's zero when lubricated, the weights, the centrifugal force): the
        largest outer-contact load of :func:`bearing_cy.static.equilibrium`. Harris' dry
        distribution (:func:`bearing_cy.static.load_distribution`) gives the dry number.

        Examples
        --------
        >>> from bearing_cy import Scenario
        >>> dry, lub = Scenario(defects=()), Scenario(defects=(), lubricated=True)
        >>> bool(lub.static_q_max() < dry.static_q_max())     # the film takes clearance
        True
        """
        _, fi, fo = self.with_(defects=()).static_state(t)
        return float(max(fo.max(), fi.max()))

    def static_state(self, t=0.0):
        """``(y0, f_in, f_out)``: this scenario's static equilibrium at time ``t``
        (:func:`bearing_cy.static.equilibrium`, its defects included) and the contact forces
        of every ball there, N.

        Examples
        --------
        >>> from bearing_cy import Scenario
        >>> y0, fi, fo = Scenario(defects=()).static_state()
        >>> round(float(fo.max()), 1) == round(Scenario(defects=()).static_q_max(), 1)
        True
        """
        k = self.kernel()
        y0 = equilibrium(self, t=t, kernel=k)
        fi, fo = k.forces(t, y0)
        return y0, fi, fo

    def bearing_damping(self, t=0.0) -> dict:
        """Radial stiffness and damping of the healthy bearing at its static equilibrium.

        The model is linearised (its analytic Jacobian) about the static equilibrium of this
        scenario without its defects, ball angles at time ``t`` (default 0: a ball at theta =
        0). Holding the shaft and moving the housing by X_h e^(i w t), the balls and films
        respond; the bearing's force on the housing is -(k + i w c) X_h at w -> 0 (1 rad/s,
        where ball inertia and film lag are below 1e-9).

        Returns
        -------
        dict
            ``k_radial`` (N/m), ``c_radial`` (N s/m), and ``zeta_housing`` and ``f_housing``
            (Hz): damping ratio and frequency of the housing-on-bearing mode of the linearised
            shaft-bearing-housing system (the mode where shaft and housing move against each
            other on the bearing, with rig damping and every contact).

        Notes
        -----
        With the default D4 law every contact's damping is beta times its tangent stiffness,
        so dry c_radial = beta k_radial (beta = 1e-5 s, Kraemer's range 0.25e-5 ... 2.5e-5 s);
        the film element adds its c_eff on top (MODEL.md §6).

        Examples
        --------
        >>> from bearing_cy import Scenario
        >>> d = Scenario().bearing_damping()
        >>> round(d["c_radial"] / d["k_radial"] * 1e5, 3)     # beta, in 1e-5 s
        1.0
        """
        import numpy as np
        check_real("t", t, "s", 0.0, 1e4)
        # the linearisation of the full model (the reduced one has the same low-frequency
        # stiffness and damping by construction, docs/model.md §5b)
        # at the paper's ball positions (slip 0): a property of the bearing, not of one
        # instant of the wander (MODEL.md D13)
        healthy = self.with_(defects=(), options=replace(self.options, balls="dynamic", slip=0.0))
        k = healthy.kernel()
        y0 = equilibrium(healthy, t, k)
        kk = k.copy()
        kk.set_modes_from_geometry(t)
        J = kk.jac(t, y0)
        n, nb = kk.n, kk.nb
        m = 2 + nb
        aH, iXh, iVh = m + 1, 1, m + 1
        Mh = k.spec.Mh
        # bearing force on the housing, linearised: M_h (housing row of J) minus its own K_h, C_h
        own = {iXh: -k.spec.Kh / Mh, iVh: -k.spec.Ch / Mh}
        u = [j for j in range(n) if j not in (0, 1, m, m + 1)]     # balls and films
        w = 1.0
        A = 1j * w * np.eye(len(u)) - J[np.ix_(u, u)]
        rhs = J[u, iXh] + 1j * w * J[u, iVh]
        resp = np.linalg.solve(A, rhs)
        row = J[aH].copy()
        for j, v in own.items():
            row[j] -= v
        H = Mh * (row[iXh] + 1j * w * row[iVh] + row[u] @ resp)
        k_rad, c_rad = float(-H.real), float(-H.imag / w)
        lam, vec = np.linalg.eig(J)
        best, zeta, f = -1.0, float("nan"), float("nan")
        Ms, Mb = k.spec.Ms, k.spec.Mb
        for i in np.flatnonzero(lam.imag > 0):
            v = vec[:, i]
            ke = (Ms * abs(v[m]) ** 2 + Mh * abs(v[m + 1]) ** 2
                  + Mb * np.sum(np.abs(v[m + 2:2 * m]) ** 2))
            rel = abs(v[1] - v[0]) / (abs(v[1]) + abs(v[0]) + 1e-300)
            score = (Ms * abs(v[m]) ** 2 + Mh * abs(v[m + 1]) ** 2) / ke * rel
            if score > best:
                best = score
                zeta = float(-lam[i].real / abs(lam[i]))
                f = float(abs(lam[i]) / (2 * np.pi))
        return {"k_radial": k_rad, "c_radial": c_rad, "zeta_housing": zeta, "f_housing": f}

    def _overrides(self):
        lub = self.lubricant
        k = lub.k_ehl if lub.k_ehl is not None else (None, None)
        c = lub.c_ehl if lub.c_ehl is not None else (None, None)
        return k, c

    def structural_damping(self):
        """(C_s, C_h), N s/m: the rig's own damping on the shaft support and on the housing's
        ground spring (used only with the grounded housing).

        ``rig_damping="paper"``: C = eta K / omega_s (Genta, eq. 18). ``"modal"`` (MODEL.md
        D12): the damping ratio ``zeta`` on the rig's modes, whatever the speed: hanging housing,
        C_s = 2 zeta sqrt(K_s (M_s + M_h)) for the shaft and housing moving together on the
        cantilever; grounded housing, C_s = 2 zeta sqrt(K_s M_s) and C_h = 2 zeta sqrt(K_h M_h).
        M_h is :attr:`housing_mass`.

        Examples
        --------
        >>> from bearing_cy import Options, Scenario
        >>> Cs, _ = Scenario(options=Options(rig_damping="modal", zeta=0.02)).structural_damping()
        >>> round(Cs, 1)            # 2 0.02 sqrt(2.638e7 (1.79 + 1.82)), N s/m
        390.3
        """
        rig, opt = self.rig, self.options
        if opt.rig_damping == "paper":
            eta = rig.loss_factor
            return eta * rig.K_s / self.speed, eta * rig.K_h / self.speed
        z, Mh = opt.zeta, self.housing_mass
        if opt.housing == "grounded":
            return 2 * z * math.sqrt(rig.K_s * rig.M_s), 2 * z * math.sqrt(rig.K_h * Mh)
        return 2 * z * math.sqrt(rig.K_s * (rig.M_s + Mh)), 0.0

    def kernel_params(self) -> KernelSpec:
        """The SI parameters of :class:`bearing_cy._model.Kernel`, a frozen
        :class:`~bearing_cy.kernel_spec.KernelSpec` (every field set here, validated)."""
        b, rig, opt = self.bearing, self.rig, self.options
        ci, co = self.contacts()
        Cs, Ch = self.structural_damping()
        grounded = opt.housing == "grounded"
        p = {
            "nb": b.n_balls, "Ms": rig.M_s, "Mh": self.housing_mass, "Mb": b.m_ball,
            "Ks": rig.K_s, "Cs": Cs, "Kh": rig.K_h if grounded else 0.0,
            "Ch": Ch if grounded else 0.0,
            "K_in": ci.K, "K_out": co.K, "Pd": b.clearance, "Fr": self.radial_load,
            "g_shaft": rig.M_s * G if opt.weights else 0.0,
            "g_ball": b.m_ball * G if opt.weights else 0.0,
            "f_centrifugal": b.m_ball * 0.5 * b.D * self.omega_c ** 2 if opt.centrifugal else 0.0,
            "unb_force": self.unbalance * self.speed ** 2, "unb_phase": self.unbalance_phase,
            "omega_s": self.speed, "omega_c": self.omega_c, "theta0": self.theta0,
            "profile": opt.defect_profile, "rb": 0.5 * b.d, "balls": opt.balls,
            "defects": [w for j, d in enumerate(self.defects)
                        for w in d.kernel_windows(b, source=j)],
            "slip": self.kinematics().kernel_params(),
        }
        # the paper's coupling: c_EHL is its damper, no D4 law
        p["cdry_in"], p["cdry_out"], p["pdry"], p["dtangent"] = 0.0, 0.0, 0.5, False
        p["film_in"] = p["film_out"] = None
        if not self.lubricated or opt.film_coupling == "series":
            self._dry_damping_params(p, ci, co)
        if not self.lubricated:
            p["coupling"] = "dry"
        else:
            p["coupling"] = opt.film_coupling
            self._film_params(p)
        _check_finite(p)
        return KernelSpec(**dict(p, defects=tuple(DefectWindow(**w) for w in p["defects"]),
                                 slip=SlipSpec(**p["slip"])))

    def _dry_damping_params(self, p, ci, co):
        """Set the D4 law's ``cdry_in``, ``cdry_out``, ``pdry``, ``dtangent`` in ``p``
        (a step of :meth:`kernel_params`)."""
        opt = self.options
        # the D4 law: on dry contacts, and across the whole approach of film elements
        law, val = opt.dry_damping, opt.dry_damping_value
        p["dtangent"] = law == "tangent"
        if law == "tangent":
            beta = 1e-5 if val is None else val
            p["cdry_in"], p["cdry_out"], p["pdry"] = 1.5 * beta * ci.K, 1.5 * beta * co.K, 0.5
        elif law == "sqrt":
            c = 1.5e-5 * ci.K if val is None else val
            p["cdry_in"], p["cdry_out"], p["pdry"] = c, c, 0.5
        elif law == "hunt_crossley":
            alpha = 0.2 if val is None else val
            p["cdry_in"], p["cdry_out"], p["pdry"] = 1.5 * alpha * ci.K, 1.5 * alpha * co.K, 1.5
        else:
            p["cdry_in"] = p["cdry_out"] = 0.0
            p["pdry"] = 0.5

    def _film_params(self, p):
        """Set the film elements ``film_in``, ``film_out`` (:class:`FilmSpec`) in ``p`` of a
        lubricated scenario (a step of :meth:`kernel_params`)."""
        opt = self.options
        (k_in, k_out), (c_in, c_out) = self._overrides()
        # an override, like the "frozen" option, makes both film coefficients constants
        frozen = opt.ehl == "frozen" or k_in is not None or c_in is not None
        qmax = _qmax(self) if frozen else None
        if frozen and (k_in is None or c_in is None) and not qmax > 1e-9:
            raise ValueError(
                f"options.ehl = 'frozen' takes the film at the static Q_max, which is "
                f"{qmax:g} N here (radial load {self.radial_load:g} N): no ball is loaded "
                f"and the film regressions have no value at Q = 0. Use "
                f"ehl = 'instantaneous', a load > 0 N (load + weights), or give "
                f"lubricant.k_ehl and c_ehl")
        q_reg = self.lubricant.q_reg
        law = opt.film_stiffness
        if law == "regression" and not frozen and opt.film_coupling == "series":
            qa = max(_qmax(self), 1.0)      # the anchor of the regression's law
        for tag, fc, k_over, c_over in zip(("film_in", "film_out"), self.films(),
                                           (k_in, k_out), (c_in, c_out)):
            f = {"lam1": fc.lam1, "kl1": fc.kl1, "kc1": fc.kc1, "c1": fc.c1, "frozen": frozen,
                 "q_reg": q_reg, "law": law, "hc1": fc.hc1, "z0": 0.0, "k_const": 0.0,
                 "c_const": 0.0}
            if frozen:
                q0 = max(qmax, 0.0)
                f["k_const"] = k_over if k_over is not None else float(
                    lubrication.k_central(fc, q0 + q_reg) if law == "central_film"
                    else lubrication.k_ehl(fc, q0))
                f["c_const"] = c_over if c_over is not None else float(
                    lubrication.c_ehl(fc, qmax))
                # a linear film, its zero the central film at the static Q_max
                f["z0"] = float(-lubrication.h_c(fc, q0 + q_reg) - q0 / f["k_const"])
            elif law == "regression" and opt.film_coupling == "series":
                f["z0"] = lubrication.regression_zero(fc, qa, q_reg)
            _check_finite(f, f"kernel parameter {tag}.")
            p[tag] = FilmSpec(**f)

    def kinematics(self):
        """The ball angles of this scenario, with its slip (:class:`bearing_cy.kinematics.
        Kinematics`, MODEL.md D13)."""
        return Kinematics.from_scenario(self)

    def kernel(self):
        """The compiled :class:`bearing_cy._model.Kernel` of this scenario."""
        from ._model import Kernel      # the compiled extension: only when a kernel is built
        return Kernel(self.kernel_params())

    # ----- (de)serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = asdict(self)
        d["defects"] = [asdict(x) for x in self.defects]
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @classmethod
    def from_dict(cls, d: dict) -> "Scenario":
        d = dict(d)
        d["bearing"] = Bearing(**d["bearing"]) if isinstance(d["bearing"], dict) else d["bearing"]
        d["rig"] = Rig(**d["rig"])
        lub = dict(d["lubricant"])
        for k in ("k_ehl", "c_ehl"):
            if isinstance(lub.get(k), list):
                lub[k] = tuple(lub[k])
        d["lubricant"] = Lubricant(**lub)
        d["defects"] = tuple(Defect(**x) for x in d["defects"])
        d["options"] = Options(**d["options"])
        return cls(**d)

    @classmethod
    def from_json(cls, s: str) -> "Scenario":
        """A Scenario from :meth:`to_json`'s text (ValueError for text that is not one)."""
        try:
            doc = json.loads(s)
        except (json.JSONDecodeError, RecursionError) as e:
            raise ValueError(f"Scenario.from_json: not valid JSON ({type(e).__name__})") from None
        if not isinstance(doc, dict):
            raise ValueError(f"Scenario.from_json: expected a JSON object of the Scenario's "
                             f"fields, got a {type(doc).__name__}")
        try:
            return cls.from_dict(doc)
        except KeyError as e:
            raise ValueError(f"Scenario.from_json: the object has no field {e}") from None

    # ----- the units people use ---------------------------------------------------------------
    @classmethod
    def from_units(cls, base=None, **params) -> "Scenario":
        """A Scenario from flat parameters, in the units people use or in SI.

        The names are those of the command line and the sweep files (one vocabulary,
        :data:`bearing_cy.units.ALIASES` converts the CLI units): ``rpm`` or ``speed_rad_s``,
        ``load_kg`` or ``load_n``, ``width_mm``, ``depth_mm``, ``angle_deg`` (the first
        defect), and ``unbalance_gmm``; ``race`` (``"outer"``, ``"inner"``, or ``"none"``:
        healthy; ``defect`` is an alias, as the command line's ``--defect``); the other
        Scenario fields in SI (``lubricated``, ``bearing``, ``defects``, ...); every
        :class:`Options` field by its name (``housing="grounded"``); and ``rig.X`` /
        ``lubricant.X`` / ``options.X`` (``**{"rig.K_s": 1e7}``). Speed and load only by a
        name that carries the unit: ``speed`` and ``load`` are refused (``Scenario(speed=...,
        load=...)`` takes them in SI).
        ``rig="cwru"`` starts from the CWRU rig preset (:func:`bearing_cy.rigs.cwru.scenario`)
        and takes its names ``end`` ("DE" or "FE"), ``hp`` (0-3), ``fault`` ("outer", "inner",
        "ball", "none"), ``size_in`` (fault diameter, in) and ``clock`` (o'clock of an
        outer-race fault); the other names lay over it.

        Parameters
        ----------
        base : Scenario, optional
            The scenario the parameters are laid over (default ``Scenario()``: the paper's
            default case); the first defect's fields change that defect, the others stay.
        **params
            The parameters above.

        Returns
        -------
        Scenario

        Raises
        ------
        TypeError
            An unknown name (with the close matches), ``speed`` or ``load`` (naming the
            unit-carrying names), or a non-number for a unit alias.
        ValueError
            A value out of range, naming the field, its SI unit and the value as given.

        Examples
        --------
        >>> from bearing_cy import Scenario
        >>> s = Scenario.from_units(rpm=1500, load_kg=22, race="inner", width_mm=1.0,
        ...                         lubricated=True)
        >>> round(s.speed, 4), round(s.load, 4), s.defects[0].race, s.defects[0].width
        (157.0796, 215.7463, 'inner', 0.001)
        >>> Scenario.from_units(rpm=1000, race="none").defects
        ()
        >>> c = Scenario.from_units(rig="cwru", end="FE", hp=1, fault="inner", size_in=0.007)
        >>> c.bearing.name, round(c.speed * 30 / 3.141592653589793), c.defects[0].race
        ('skf6203', 1772, 'inner')
        """
        if isinstance(params.get("rig"), str):
            # a rig preset (bearing_cy.rigs registers them): its own names build the base, the
            # rest lay over it
            params = dict(params)
            name = params.pop("rig")
            if name not in RIG_PRESETS:
                raise ValueError(f"rig = {name!r}: unknown rig preset; accepted: "
                                 f"{', '.join(sorted(RIG_PRESETS)) or 'none'}")
            build, own = RIG_PRESETS[name]
            base = build(**{k: params.pop(k) for k in list(params) if k in own})
        si, given = flat_si(params)
        try:
            return _laid_over(cls() if base is None else base, si)
        except ValueError as e:
            # the check names the SI field: say what was given, in its unit
            msg, aliased = str(e), [(n, k) for n, k in given.items() if k in ALIASES]
            for n, k in aliased:
                if msg.startswith((f"{n} ", f"defect.{n} ")):
                    raise ValueError(f"{msg} (from {k} = {params[k]!r})") from None
            raise

    def __repr__(self):
        """Multi-line, one field a line, the units in comments; ``eval`` of it (with Scenario,
        Defect, Rig, Lubricant, Options, Bearing imported) gives back an equal Scenario. Rig,
        lubricant and options show only the fields that differ from their defaults."""
        b = self.bearing
        try:
            bearing = repr(b.name) if preset(b.name) == b else repr(b)
        except (ValueError, TypeError):
            bearing = repr(b)
        defects = "(" + "".join(f"{d!r}, " for d in self.defects).rstrip(" ") + ")"
        dnote = "; ".join(f"{d.race}, {d.width * 1e3:g} mm wide, {d.depth * 1e3:g} mm deep at "
                          f"{math.degrees(d.angle):g} deg" for d in self.defects) or "healthy"
        rows = [(f"bearing={bearing}", f"{b.n_balls} balls, d = {b.d * 1e3:g} mm, "
                                       f"D = {b.D * 1e3:g} mm"),
                (f"speed={self.speed!r}", f"rad/s = {rpm_of(self.speed):.6g} rpm"),
                (f"load={self.load!r}", f"N, applied = {self.load / G:.6g} kg"),
                (f"lubricated={self.lubricated!r}", ""),
                (f"defects={defects}", dnote),
                (f"unbalance={self.unbalance!r}", "kg m"),
                (f"unbalance_phase={self.unbalance_phase!r}", "rad"),
                (f"theta0={self.theta0!r}", "rad, cage angle at t = 0"),
                (f"rig={_changed(self.rig)}", "SI; defaults not shown"),
                (f"lubricant={_changed(self.lubricant)}",
                 "SI; used when lubricated" if self.lubricated else "SI; unused (dry)"),
                (f"options={_changed(self.options)}", "")]
        w = max(len(r[0]) for r in rows if len(r[0]) < 48) + 1
        lines = []
        for i, (code, note) in enumerate(rows):
            code += "," if i < len(rows) - 1 else ")"
            lines.append(f"{code:<{w}}  # {note}" if note else code)
        return "Scenario(" + "\n         ".join(lines)


def _check_finite(p, where="kernel parameter"):
    """No NaN or inf reaches the compiled kernel: name the derived parameter that is not
    finite (a combination of valid inputs can still overflow)."""
    for k, v in p.items():
        if isinstance(v, dict):
            _check_finite(v, f"{where} {k}.")
        elif isinstance(v, list):
            for i, x in enumerate(v):
                if isinstance(x, (dict, list)):
                    _check_finite(x if isinstance(x, dict) else dict(enumerate(x)),
                                  f"{where} {k}[{i}].")
                else:
                    _check_finite({i: x}, f"{where} {k}")
        elif isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{where}{'' if where.endswith('.') else ' '}{k} = {v} is not "
                             f"finite: this combination of inputs is outside the model's range")


def _qmax(s: Scenario) -> float:
    return load_distribution(s)["q_max"]


# ----- Scenario.from_units: the flat names, laid over a base --------------------------------
DEFECT_FIELDS = ("race", "width", "depth", "angle", "ball")


def _flat_names():
    """Every name :meth:`Scenario.from_units` takes."""
    nested = [f"{pre}.{f.name}" for pre, cls in (("rig", Rig), ("lubricant", Lubricant),
                                                 ("options", Options)) for f in fields(cls)]
    return ({f.name for f in fields(Scenario)} | {f.name for f in fields(Options)}
            | set(DEFECT_FIELDS) | set(ALIASES) | set(nested))


def _unknown_parameter(name, accepted):
    return "Scenario.from_units: " + unknown_name_message("parameter", name, accepted)


def flat_si(params, extra=(), unknown=_unknown_parameter):
    """The flat names of :meth:`Scenario.from_units` in SI, checked: the one parser of the
    command line's, the sweep files' and the study's parameters.

    CLI-unit aliases are converted (:data:`bearing_cy.units.ALIASES`), ``defect`` is
    ``race``, ``options.X`` is ``X``. ``extra`` names (a sweep's run and solver options) pass
    through unchanged. Returns ``(si, given)``: the SI parameters and, for each, the name it
    was given by.

    Raises
    ------
    TypeError
        An unknown name (``unknown(name, accepted)`` is the message), ``speed`` or ``load``
        (the names that carry the unit), or a non-number for a unit alias.
    ValueError
        A name given twice (an alias and its SI name).

    Examples
    --------
    >>> si, _ = flat_si({"rpm": 1500, "options.balls": "quasistatic", "defect": "inner"})
    >>> round(si["speed"], 4), si["balls"], si["race"]
    (157.0796, 'quasistatic', 'inner')
    """
    names = (_flat_names() - set(UNIT_NAMES)) | set(extra)
    si, given = {}, {}
    if "defect" in params:                  # the command line's name of the race
        if "race" in params:
            raise ValueError("Scenario.from_units: 'race' given twice (as 'race' and its "
                             "alias 'defect')")
        params = {("race" if k == "defect" else k): v for k, v in params.items()}
    for k, v in params.items():
        if k in UNIT_NAMES and k not in names:
            a, b = UNIT_NAMES[k]
            raise TypeError(f"Scenario.from_units: {k!r} does not say its unit; give {a!r} "
                            f"or {b!r} (e.g. load_kg=22 is 215.7 N, load_n=22 is 22 N), or "
                            f"Scenario({k}=...) in SI")
        if k not in names:
            raise TypeError(unknown(k, sorted(names)))
        name = k[len("options."):] if k.startswith("options.") else k
        name, value = to_si(name, v)
        if name in si:
            raise ValueError(f"Scenario.from_units: {name!r} given twice (as {given[name]!r} "
                             f"and {k!r}: an alias and its SI name?)")
        si[name], given[name] = value, k
    return si, given


def _laid_over(base, p):
    """``base`` with the SI parameters ``p`` (flat names, aliases converted) laid over it."""
    scen = {f.name for f in fields(Scenario)}
    opt_names = {f.name for f in fields(Options)}
    sc = {k: v for k, v in p.items() if k in scen}
    opt = {k: v for k, v in p.items() if k in opt_names}
    rig = {k[4:]: v for k, v in p.items() if k.startswith("rig.")}
    lub = {k[10:]: v for k, v in p.items() if k.startswith("lubricant.")}
    dfx = {k: v for k, v in p.items() if k in DEFECT_FIELDS}
    for key, changes in (("options", opt), ("rig", rig), ("lubricant", lub)):
        if changes:
            sc[key] = replace(sc.get(key, getattr(base, key)), **changes)
    if dfx:
        defects = tuple(sc.get("defects", base.defects))
        if dfx.get("race") == "none":
            sc["defects"] = ()
        else:
            d0 = defects[0] if defects else Defect()
            sc["defects"] = (replace(d0, **dfx),) + defects[1:]
    return base.with_(**sc) if sc else base


def _changed(obj):
    """``Rig(K_s=1e7)``: the dataclass with only the fields that differ from its defaults."""
    default = type(obj)()
    diff = ", ".join(f"{f.name}={getattr(obj, f.name)!r}" for f in fields(obj)
                     if getattr(obj, f.name) != getattr(default, f.name))
    return f"{type(obj).__name__}({diff})"


def _other_parameters():
    """The numpydoc "Other Parameters" of Scenario: the Parameters sections of Rig, Lubricant
    and Options with their names prefixed, so that ``help(Scenario)`` documents them where they
    are written once."""
    import textwrap
    out = ["Other Parameters", "----------------"]
    for pre, cls in (("rig", Rig), ("lubricant", Lubricant), ("options", Options)):
        doc = textwrap.dedent("\n".join(cls.__doc__.splitlines()[1:]))
        body = doc.split("Parameters\n----------\n", 1)[1]
        for line in body.splitlines():
            if line.strip() and set(line.strip()) <= {"-"}:      # the next section's rule
                out.pop()                                      # its title
                break
            if line and not line[0].isspace():                  # "name, name2 : type"
                head, _, typ = line.partition(" : ")
                line = ", ".join(f"{pre}.{n.strip()}" for n in head.split(",")) + " : " + typ
            out.append(line)
    return textwrap.indent("\n".join(out).rstrip() + "\n\n", "    ")


if Scenario.__doc__ and Rig.__doc__ and Lubricant.__doc__ and Options.__doc__:   # not -OO
    Scenario.__doc__ = Scenario.__doc__.replace("    Examples\n    --------",
                                                _other_parameters() + "    Examples\n    --------")

"""The assumptions the Lyapunov identity needs, as named objects, and the configurations run.

A configuration is a law variant plus a choice for each assumption. The
paper's own setting is the ``paper`` variant with every assumption held; the
implementable law replaces the true F2 in Q2_dot by its estimate, which the
``corrected`` variant compensates for.
"""

from __future__ import annotations

from dataclasses import dataclass

from symbolic.config import VARIANTS

__all__ = [
    "Assumption",
    "ASSUMPTIONS",
    "LUMPED_CONSTANT",
    "Q2_TRUE_F2",
    "KNOWN_INERTIA",
    "DOMAIN",
    "ESTIMATE_BOUNDS",
    "INPUTS_INSIDE_LIMITS",
    "Configuration",
    "CONFIGURATIONS",
]


@dataclass(frozen=True)
class Assumption:
    """A named hypothesis: ``name`` as used in code and report, ``statement`` in words, ``latex``."""

    name: str
    statement: str
    latex: str
    droppable: bool  # the tool derives the residual without it
    source: str


LUMPED_CONSTANT = Assumption(
    "lumped_constant",
    "the lumped terms are constant along solutions: F1_dot = F2_dot = F3_dot = 0 in the derivatives of "
    "(F_i - F_i_hat)^2/(2 gamma_i) in (14), (29), (34)",
    r"\dot F_1 = \dot F_2 = \dot F_3 = 0",
    True,
    "implicit in (17), (30), (37) of the paper",
)
Q2_TRUE_F2 = Assumption(
    "q2_true_f2",
    "Q2_dot in T2 (41) is the true rate of Q2, i.e. uses the true F2 (the sway acceleration F2/m22); "
    "dropped, it uses the certainty-equivalent F2_hat/m22 as the implemented law does",
    r"\dot Q_2 \text{ in (41) uses } F_2 \text{ (not } \hat F_2)",
    True,
    "implicit in (40)-(42) of the paper",
)
KNOWN_INERTIA = Assumption(
    "known_inertia",
    "the controller's m11, m22, m33 are the plant's (the lumped terms absorb damping and disturbances only)",
    r"m_{ii}^{\text{ctrl}} = m_{ii}^{\text{plant}}",
    False,
    "structure of (13), (25), (33); the proof uses one set of masses for plant and law",
)
DOMAIN = Assumption(
    "domain",
    "vp > 0 and vp cos(psi_e) != 0 (rd (26) is defined); all identities are identities of rational "
    "functions there (Assumption 1 gives vp >= vp_min > 0; |psi_e| < pi/2 is not guaranteed by the paper)",
    r"v_p > 0,\ v_p\cos\psi_e \ne 0",
    False,
    "Assumption 1 and (26)",
)
ESTIMATE_BOUNDS = Assumption(
    "estimate_bounds",
    "the true lumped terms lie in the projection intervals: |F_i| <= F_i_hat_max (i = 1, 2, 3) along solutions; "
    "only the projection lemma uses it (dropped, z3 finds a state where the projection raises V6_dot)",
    r"|F_i| \le \bar F_i",
    True,
    "uuv-dsmc projection ([options] F1_hat_max, F2_hat_max, F3_hat_max); standard in Ioannou & Sun (1996) sec. 8.5",
)
INPUTS_INSIDE_LIMITS = Assumption(
    "inputs_inside_limits",
    "the actuator guards are inactive: tau_u_min < tau_u < tau_u_max and |tau_r| < tau_r_max (tau_u_min = "
    "-tau_u_max where [options] tau_u_min is left out; the surge interval need not be symmetric), so neither the "
    "clamp nor the anti-windup acts and the law is the paper's (the proof builds it with guards off). Tracking "
    "holds tau_u = -F1 (13) and tau_r = -F3 (33): at the target it asks -tau_u_max < F1 < -tau_u_min, |F3| < tau_r_max",
    r"\tau_{u,\min} < \tau_u < \tau_{u,\max},\ |\tau_r| < \tau_{r,\max}",
    False,
    "uuv-dsmc guards ([options] tau_u_min, tau_u_max, tau_r_max; symbolic/guards.py); "
    "the proof's setting.proof_options",
)
ASSUMPTIONS = (LUMPED_CONSTANT, Q2_TRUE_F2, KNOWN_INERTIA, DOMAIN, ESTIMATE_BOUNDS, INPUTS_INSIDE_LIMITS)


@dataclass(frozen=True)
class Configuration:
    """One run of the Lyapunov chain: variant, and whether each droppable assumption is held."""

    variant: str
    lumped_constant: bool
    q2_true_f2: bool

    @property
    def name(self) -> str:
        held = [a.name for a in (LUMPED_CONSTANT, Q2_TRUE_F2) if getattr(self, a.name)]
        dropped = [a.name for a in (LUMPED_CONSTANT, Q2_TRUE_F2) if not getattr(self, a.name)]
        return f"{self.variant} | held: {', '.join(held) or '-'} | dropped: {', '.join(dropped) or '-'}"

    @property
    def short(self) -> str:
        f = "Fdot=0" if self.lumped_constant else "Fdot free"
        q = "Q2dot(F2)" if self.q2_true_f2 else "Q2dot(F2_hat)"
        return f"{self.variant}, {f}, {q}"

    @property
    def must_hold(self) -> frozenset[str] | None:
        """Lemmas that must hold here (failure -> non-zero exit); None: residuals are derived, not required.

        The paper's setting must reproduce every printed step. The implementable
        corrected law must reproduce (44) and every step its F2 law does not
        change; (32), (37), (40) print the adaptive law (31) it replaces.
        """
        if self.lumped_constant and self.variant == "paper" and self.q2_true_f2:
            return frozenset(LYAPUNOV_STEPS)
        if self.lumped_constant and self.variant == "corrected" and not self.q2_true_f2:
            return frozenset(LYAPUNOV_STEPS) - {"(32)", "(37)", "(40)"}
        return None


LYAPUNOV_STEPS = ("(12)", "(17)", "(22)", "(24)", "(30)", "(32)", "(37)", "(40)", "(42)", "(44)")

CONFIGURATIONS = tuple(
    Configuration(variant, fc, q2) for variant in VARIANTS for q2 in (True, False) for fc in (True, False)
)

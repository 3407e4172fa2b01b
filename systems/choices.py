"""The built-in choices of the controller and feedforward seams: one line each.

The contracts, stated once:

- A **controller**'s factory takes the Scenario and returns a System that keeps
  systems/controller_contract.py (its ports; sampled at `scenario.controller.period`).
  Its parameters dataclass has a `period` [s] field, the loop's sample period.
- A **feedforward**'s factory takes the Scenario and returns a System whose output 0 is
  (k_V, k_F), read by the controller's `feedforward_gains`, and whose inputs, if any,
  are among the controller's optional outputs (`u_pid`, `tracking_errors`), connected by
  name. It samples at `scenario.controller.period`, if it samples at all.
- An **approach**'s factory takes the Scenario and the controller System and returns
  the System that takes its place, keeping the same contract (systems/guarded_approach.py).
- A **contour**'s parameters have `geometry()` → a systems/contour.py ContourGeometry
  and `errors(path)`; they are registered in systems/contour.py.

A new built-in is one file (its parameters and system) and one line below; a user's
package adds lines of its own the same way (diagrams/plugins.py).
"""

from contour_tracking.systems.admittance_controller import (
    AdmittanceController,
    AdmittanceControllerParameters,
)
from contour_tracking.systems.feedforward import ConstantGains, NoFeedforward, constant_gains
from contour_tracking.systems.fuzzy_tuner import FuzzyFeedforwardTuner, FuzzyTunerParameters
from contour_tracking.systems.guarded_approach import (
    GuardedApproach,
    GuardedController,
    NoApproach,
)
from contour_tracking.systems.hybrid_controller import (
    HybridController,
    HybridControllerParameters,
)
from contour_tracking.systems.impedance_controller import (
    ImpedanceController,
    ImpedanceControllerParameters,
)
from contour_tracking.systems.parallel_controller import (
    ParallelController,
    ParallelControllerParameters,
)
from contour_tracking.systems.registry import Choice, Registry, around_defaults

CONTROLLERS = Registry("controller", "factory(scenario) -> System keeping the contract")
FEEDFORWARD = Registry("feedforward", "factory(scenario) -> System, output 0 = (k_V, k_F)")
APPROACH = Registry("approach", "factory(scenario, controller) -> System keeping the contract")


def _on_the_arm(system):
    """A built-in controller's factory: the system on the scenario's arm and wall."""
    return lambda s: system(l1=s.arm.l1, l2=s.arm.l2, wall=s.wall.geometry(), params=s.controller)


HYBRID, IMPEDANCE, ADMITTANCE, PARALLEL = (
    CONTROLLERS.register(
        Choice(
            name,
            params,
            _on_the_arm(system),
            around_defaults(params, gains),
            uses_feedforward=name == "hybrid",
        )
    )
    for name, params, system, gains in (
        (
            "hybrid",
            HybridControllerParameters,
            HybridController,
            ("k_Pf", "k_Df", "k_Pv", "k_Iv", "k_Dv"),
        ),
        (
            "impedance",
            ImpedanceControllerParameters,
            ImpedanceController,
            ("stiffness_normal", "stiffness_tangent", "damping_normal", "damping_tangent"),
        ),
        (
            "admittance",
            AdmittanceControllerParameters,
            AdmittanceController,
            ("stiffness", "damping", "force_proportional", "force_integral"),
        ),
        (
            "parallel",
            ParallelControllerParameters,
            ParallelController,
            (
                "stiffness_tangent",
                "stiffness_normal",
                "damping",
                "force_proportional",
                "force_integral",
            ),
        ),
    )
)

FEEDFORWARD.register(Choice("constant", ConstantGains, lambda s: constant_gains(s.feedforward)))
FEEDFORWARD.register(
    Choice(
        "fuzzy",
        FuzzyTunerParameters,
        lambda s: FuzzyFeedforwardTuner(params=s.feedforward, period=s.controller.period),
    )
)
FEEDFORWARD.register(Choice("none", NoFeedforward, lambda s: constant_gains(s.feedforward)))

APPROACH.register(Choice("none", NoApproach, lambda s, controller: controller))
APPROACH.register(
    Choice(
        "guarded",
        GuardedApproach,
        lambda s, controller: GuardedController(
            controller,
            l1=s.arm.l1,
            l2=s.arm.l2,
            surface=s.wall.geometry(),
            params=s.approach,
            period=s.controller.period,
        ),
    )
)

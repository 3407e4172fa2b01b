"""The built-in choices of the controller and feedforward seams: one line each.

The contracts, stated once:

- A **controller**'s factory takes the Scenario and returns a System that keeps
  systems/controller_contract.py (its ports; sampled at `scenario.controller.period`).
  Its parameters dataclass has a `period` [s] field, the loop's sample period.
- A **feedforward**'s factory takes the Scenario and returns a System whose output 0 is
  (k_V, k_F), read by the controller's `feedforward_gains`; an optional output
  `feedforward_torque` (2, N·m) is added to the controller's joint_torque_command before
  the motors (for any controller). Its inputs, if any, are connected by name: the
  controller's outputs (`joint_torque_command`, `u_pid`, `tracking_errors`) or the
  loop's signals (`arm_state`, `force_measured`, `references`). It samples at
  `scenario.controller.period`, if it samples at all.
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
from contour_tracking.systems.disturbance_observer import (
    DisturbanceObserver,
    DisturbanceObserverParameters,
)
from contour_tracking.systems.feedforward import ConstantGains, NoFeedforward, constant_gains
from contour_tracking.systems.friction_feedforward import (
    AdaptiveFriction,
    AdaptiveFrictionParameters,
    FrictionModelFeedforward,
    FrictionModelParameters,
)
from contour_tracking.systems.fuzzy_tuner import FuzzyFeedforwardTuner, FuzzyTunerParameters
from contour_tracking.systems.gradient_tuner import (
    GradientFeedforwardTuner,
    GradientTunerParameters,
)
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
from contour_tracking.systems.iterative_learning import (
    IterativeLearning,
    IterativeLearningParameters,
)
from contour_tracking.systems.parallel_controller import (
    ParallelController,
    ParallelControllerParameters,
)
from contour_tracking.systems.planar_arm import UrdfArm
from contour_tracking.systems.registry import Choice, Registry, around_defaults

CONTROLLERS = Registry("controller", "factory(scenario) -> System keeping the contract")
FEEDFORWARD = Registry("feedforward", "factory(scenario) -> System, output 0 = (k_V, k_F)")
APPROACH = Registry("approach", "factory(scenario, controller) -> System keeping the contract")


def _on_the_arm(system):
    """A built-in controller's factory: the system on the scenario's arm (the SCARA's
    l1, l2, or a UrdfArm) and wall."""

    def factory(s):
        if isinstance(s.arm, UrdfArm):
            return system(wall=s.wall.geometry(), params=s.controller, arm=s.arm)
        return system(l1=s.arm.l1, l2=s.arm.l2, wall=s.wall.geometry(), params=s.controller)

    return factory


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
        around_defaults(FuzzyTunerParameters, ("learning_rate",)),
    )
)
FEEDFORWARD.register(Choice("none", NoFeedforward, lambda s: constant_gains(s.feedforward)))
FEEDFORWARD.register(
    Choice(
        "gradient",
        GradientTunerParameters,
        lambda s: GradientFeedforwardTuner(params=s.feedforward, period=s.controller.period),
        around_defaults(GradientTunerParameters, ("learning_rate",)),
    )
)


def _friction_model(s):
    """The model-based friction feedforward on the scenario's own friction and damping."""
    friction = s.friction
    return FrictionModelFeedforward(
        Fc=(getattr(friction, "Fc1", 0.0), getattr(friction, "Fc2", 0.0)),
        B=(s.arm.B1, s.arm.B2),
        velocity_scale=getattr(friction, "velocity_scale", 1e-3),
        params=s.feedforward,
        period=s.controller.period,
    )


FEEDFORWARD.register(
    Choice("friction_model", FrictionModelParameters, _friction_model, adds_torque=True)
)
FEEDFORWARD.register(
    Choice(
        "adaptive_friction",
        AdaptiveFrictionParameters,
        lambda s: AdaptiveFriction(arm=s.arm, params=s.feedforward, period=s.controller.period),
        {"adaptation_rate": (2.0, 200.0), "bandwidth": (1.0, 100.0)},  # γ ≤ 250/s, in range
        adds_torque=True,
    )
)
FEEDFORWARD.register(
    Choice(
        "disturbance_observer",
        DisturbanceObserverParameters,
        lambda s: DisturbanceObserver(arm=s.arm, params=s.feedforward, period=s.controller.period),
        around_defaults(DisturbanceObserverParameters, ("bandwidth",)),
        adds_torque=True,
    )
)


def _iterative_learning(s):
    """The learning feedforward over the stretch the references repeat."""
    surface = s.wall.geometry()
    return IterativeLearning(
        arm=s.arm,
        surface=surface,
        start_s=surface.frame(*s.start.tip).s,
        distance=s.references.distance,
        params=s.feedforward,
        period=s.controller.period,
    )


FEEDFORWARD.register(
    Choice(
        "iterative_learning",
        IterativeLearningParameters,
        _iterative_learning,
        adds_torque=True,
    )
)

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

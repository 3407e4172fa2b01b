"""A force sensor at the tool: the 2-D contact force in the world frame, as measured
(docs/model.md §11). Each imperfection is optional and off by default: a first-order lag, a
constant bias, and seeded Gaussian noise sampled at the controller's period."""

from dataclasses import dataclass, field

from pydrake.common import RandomDistribution
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    FirstOrderLowPassFilter,
    Gain,
    RandomSource,
)

from contour_tracking.systems.parameter_checks import Checked, ParameterError, non_negative, pair


@dataclass
class ForceSensorParameters(Checked):
    """What the sensor adds to the true contact force F (each 0 = off)."""

    noise_std: float = 0.0  # N, σ of the Gaussian noise on each axis
    seed: int = 0  # [–] of the noise: the same seed, the same noise
    bias: list[float] = field(default_factory=lambda: [0.0, 0.0])  # N, (x, y), constant
    time_constant: float = 0.0  # s, τ_s of a first-order lag; 0 = none

    @property
    def ideal(self) -> bool:
        """Whether the sensor reads F exactly (nothing on)."""
        return self.noise_std == 0.0 and self.time_constant == 0.0 and not any(self.bias)

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *non_negative(f"{path}.noise_std", self.noise_std, "N"),
            *non_negative(f"{path}.time_constant", self.time_constant, "s"),
            *pair(f"{path}.bias", self.bias, "(b_x, b_y) in N"),
            *self._seed_errors(f"{path}.seed"),
        ]

    def _seed_errors(self, path: str) -> list[ParameterError]:
        if 0 <= self.seed <= MAX_SEED:
            return []
        return [ParameterError(path, self.seed, f"in [0, {MAX_SEED}]", note=" (a 32-bit seed)")]


MAX_SEED = 2**32 - 1  # the noise generator's seed is 32 bits


class ForceSensor(Diagram):
    """F_measured = lag(F) + bias + σ·w_k, w_k standard normal per axis, held over each
    sampling period (docs/model.md §11).

    .. pydrake_system::
        name: ForceSensor
        input_ports:
        - contact_force
        output_ports:
        - force_measured

    contact_force is the environment's force on the tool [N] (WallContact's
    tool_tip_force); force_measured is what the sensor reports [N], world frame. Built
    from Drake primitives (C++): FirstOrderLowPassFilter for the lag, RandomSource for the
    noise, a ConstantVectorSource for the bias. The noise is drawn at each sample from
    the context's random state: seed it with `SetRandomContext(context,
    RandomGenerator(params.seed))`, as diagrams/build.py does.
    """

    def __init__(self, *, params: ForceSensorParameters, period: float):
        super().__init__()
        params.validate()
        builder = DiagramBuilder()
        terms = [any(params.bias), params.noise_std > 0.0]
        adder = builder.AddNamedSystem("sum", Adder(1 + sum(terms), 2))
        if params.time_constant > 0.0:
            lag = builder.AddNamedSystem("lag", FirstOrderLowPassFilter(params.time_constant, 2))
            builder.Connect(lag.get_output_port(), adder.get_input_port(0))
            builder.ExportInput(lag.get_input_port(), "contact_force")
        else:
            builder.ExportInput(adder.get_input_port(0), "contact_force")
        term = 1
        if terms[0]:
            bias = builder.AddNamedSystem("bias", ConstantVectorSource(list(params.bias)))
            builder.Connect(bias.get_output_port(), adder.get_input_port(term))
            term += 1
        if terms[1]:
            noise = builder.AddNamedSystem(
                "noise", RandomSource(RandomDistribution.kGaussian, 2, period)
            )
            scale = builder.AddNamedSystem("noise_std", Gain(params.noise_std, 2))
            builder.Connect(noise.get_output_port(), scale.get_input_port())
            builder.Connect(scale.get_output_port(), adder.get_input_port(term))
        builder.ExportOutput(adder.get_output_port(), "force_measured")
        builder.BuildInto(self)

"""A logged joint torque played back as an input (docs/model.md §20.5): the open-loop
form of the output-error identification drives the arm with it in place of a controller.
"""

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial


class TorqueReplay(Diagram):
    """τ(t) from the samples τ_k [N·m] (N, n) at the times t_k [s] (N,), uniform with
    period `period`.

    .. pydrake_system::
        name: TorqueReplay
        output_ports:
        - torque

    `held` (the project's log: what the motors applied): τ_k over [t_k, t_k+1), a C++
    TrajectorySource read by a ZeroOrderHold of `period` at each t_k. The hold's discrete
    state changes only between integrator steps, where a held trajectory alone would
    jump inside the step that ends at t_k (its last stage reads τ_k) and make the error
    control shrink every step. Not `held` (a torque sampled at t_k): linear between the
    samples, a TrajectorySource alone. It covers [t_0, t_N−1].
    """

    def __init__(self, t, tau, period: float, held: bool = True):
        super().__init__()
        t, tau = np.asarray(t, dtype=float), np.asarray(tau, dtype=float)
        builder = DiagramBuilder()
        if held:
            trajectory = PiecewisePolynomial.ZeroOrderHold(t, tau.T)
        else:
            trajectory = PiecewisePolynomial.FirstOrderHold(t, tau.T)
        source = builder.AddNamedSystem("samples", TrajectorySource(trajectory))
        port = source.get_output_port()
        if held:
            hold = builder.AddNamedSystem(
                "hold", ZeroOrderHold(period, tau.shape[1], offset_sec=float(t[0]))
            )
            builder.Connect(port, hold.get_input_port())
            port = hold.get_output_port()
        builder.ExportOutput(port, "torque")
        builder.BuildInto(self)

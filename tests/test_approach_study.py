"""The approach study's passive-impact bound (diagrams/studies/approach_study.py)."""

import numpy as np
import pytest

from contour_tracking.diagrams.build import start_positions
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.approach_study import (
    effective_normal_mass,
    passive_peak_per_speed,
)
from contour_tracking.systems.analytic_arm import mass_matrix
from contour_tracking.systems.kinematics import tool_tip_jacobian


def test_effective_mass_at_the_thesis_start_pose():
    scenario = load_scenario("thesis_ch3")
    mass, normal = effective_normal_mass(scenario)
    assert normal == pytest.approx((-1.0, 0.0))
    assert mass == pytest.approx(21.0, abs=0.5)  # issue 27: Λ_xx ≈ 21 kg
    # The plant's M against the closed form (systems/analytic_arm.py): Λ_xx = 1/(J M⁻¹ Jᵀ)_xx.
    q = start_positions(scenario)
    J = np.array(tool_tip_jacobian(*q, scenario.arm.l1, scenario.arm.l2))
    M = np.array(mass_matrix(scenario.arm, q[1]))
    assert mass == pytest.approx(1.0 / (J @ np.linalg.solve(M, J.T))[0, 0], rel=1e-12)
    # √(k·Λ) + k_b with the thesis wall, 1e5 N/m and 200 N·s/m.
    assert passive_peak_per_speed(scenario) == pytest.approx(np.sqrt(1e5 * mass) + 200.0)

"""Writes the example's foreign-style CSV (docs/howto/identify.md): the identification
experiment identification/excitation.yaml simulated with the true parameters TRUTH and
0.5 N of force-sensor noise, then logged as another lab's rig might: time in ms, joint
angles in degrees read through a 2¹⁸-count encoder, the applied torques in mN·m, the
force in N; its own column names (identification/example/columns.yaml maps them).

    .venv/bin/python identification/example/make_csv.py identification/example/arm_log.csv

Further KEY=VALUE arguments override the experiment (a validation log: another seed, an
other trajectory), e.g. `... out/validation.csv sensor.seed=8 controller.press_force=25`.
"""

import csv
import sys

import numpy as np

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.scenario import load_scenario

SCENARIO = "identification/excitation.yaml"
# The arm the log is "measured" on: excitation.yaml's values moved by 5-20 %, so that
# the fit starts away from them.
TRUTH = {
    "friction.Fc1": 2.3,
    "arm.B1": 2.7,
    "friction.Fc2": 0.17,
    "arm.B2": 0.66,
    "wall.k_wall": 1.2e5,
    "wall.k_b_wall": 240.0,
    "friction.velocity_scale": 1.3e-3,
}
NOISE = ["sensor.noise_std=0.5", "sensor.seed=7"]
ENCODER_STEP = 360.0 / 2**18  # deg
HEADER = ["time_ms", "shoulder_deg", "elbow_deg", "shoulder_mNm", "elbow_mNm", "fx_N", "fy_N"]


def main(path: str, extra: list[str]) -> None:
    overrides = [f"{k}={v!r}" for k, v in TRUTH.items()] + NOISE + extra
    logs = simulate(load_scenario(SCENARIO, overrides)).logs
    q = np.round(np.degrees(logs["q"]) / ENCODER_STEP) * ENCODER_STEP
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f, lineterminator="\n")
        out.writerow(HEADER)
        for t, (q1, q2), (tau1, tau2), (fx, fy) in zip(
            logs["t"], q, 1e3 * logs["tau"], logs["F_measured"], strict=True
        ):
            out.writerow(
                [
                    f"{1e3 * t:.0f}",
                    f"{q1:.4f}",
                    f"{q2:.4f}",
                    f"{tau1:.1f}",
                    f"{tau2:.1f}",
                    f"{fx:.2f}",
                    f"{fy:.2f}",
                ]
            )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])

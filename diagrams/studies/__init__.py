"""The studies: many-run and reporting work built on the diagram core (sweep, ablation,
calibration, derivative study, claim robustness, the reproduction, its claims and figures)."""

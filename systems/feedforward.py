"""The feedforward gains K_R = diag(k_V, k_F) of eq. 3.2.10 that are not tuned online:
constant gains (Table 3.2.1) or none. The fuzzy tuner is systems/fuzzy_tuner.py."""

from dataclasses import dataclass

from pydrake.systems.primitives import ConstantVectorSource


@dataclass
class ConstantGains:
    """Constant feedforward gains K_R = diag(k_V, k_F) (Table 3.2.1); any finite value."""

    k_V: float = 1.5  # N·s/m, feedforward gain on ref_t
    k_F: float = 1.5  # N/N, feedforward gain on ref_n


@dataclass
class NoFeedforward:
    """K_R = 0: the PID terms alone (an ablation)."""


def constant_gains(params: ConstantGains | NoFeedforward) -> ConstantVectorSource:
    """(k_V, k_F) held constant: the gains of ConstantGains, zeros for NoFeedforward."""
    gains = [params.k_V, params.k_F] if isinstance(params, ConstantGains) else [0.0, 0.0]
    return ConstantVectorSource(gains)

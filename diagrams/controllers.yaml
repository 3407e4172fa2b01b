# The benchmark's controllers: name → the overrides that choose it and its gains.
# Written by `contour tune` (diagrams/studies/tuning.py); the thesis's entries keep
# Table 3.2.2's gains, the others are the tuning's winners (Optuna TPE) on
# thesis_ch3, score = RMS force error + 100 N/m · RMS e_s
# + 1 N/s · time off the wall after first contact.
controllers:
  hybrid_fuzzy:
    - "feedforward=!FuzzyTunerParameters {}"
  hybrid_constant:
    - "feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"
  hybrid_none:
    - "feedforward=!NoFeedforward {}"
  hybrid:  # score 1.2316
    - "controller=!HybridControllerParameters {}"
    - "feedforward=!FuzzyTunerParameters {}"
    - "controller.k_Pf=4.678848234180778"
    - "controller.k_Df=0.04221148014645005"
    - "controller.k_Pv=377.2129744910604"
    - "controller.k_Iv=701.9543166187563"
    - "controller.k_Dv=1.5070024399848763"
  impedance:  # score 5.5770
    - "controller=!ImpedanceControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness_normal=15209.76100129193"
    - "controller.stiffness_tangent=16409.09467542575"
    - "controller.damping_normal=262.3416667859955"
    - "controller.damping_tangent=63.022735488959675"
  admittance:  # score 0.4072
    - "controller=!AdmittanceControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness=4897.092141489257"
    - "controller.damping=724.9094497253728"
    - "controller.force_proportional=2.9272092013005353e-05"
    - "controller.force_integral=0.0013369010330404245"
  parallel:  # score 0.2132
    - "controller=!ParallelControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness_tangent=1871.3830980611936"
    - "controller.stiffness_normal=1088.6038421792675"
    - "controller.damping=896.148762079515"
    - "controller.force_proportional=3.8931051077861896"
    - "controller.force_integral=22.27428116872082"
  hybrid_fuzzy_tuned:  # score 1.1762
    - "controller=!HybridControllerParameters {}"
    - "feedforward=!FuzzyTunerParameters {}"
    - "feedforward.learning_rate=0.0009425409964261956"
  hybrid_gradient_tuned:  # score 1.4058
    - "controller=!HybridControllerParameters {}"
    - "feedforward=!GradientTunerParameters {}"
    - "feedforward.learning_rate=4.821131958558405"
  hybrid_adaptive_friction_tuned:  # score 0.2791
    - "controller=!HybridControllerParameters {}"
    - "feedforward=!AdaptiveFrictionParameters {}"
    - "feedforward.adaptation_rate=111.44231552301952"
    - "feedforward.bandwidth=9.732540635178795"
  hybrid_disturbance_observer_tuned:  # score 0.2663
    - "controller=!HybridControllerParameters {}"
    - "feedforward=!DisturbanceObserverParameters {}"
    - "feedforward.bandwidth=10.123056663780485"

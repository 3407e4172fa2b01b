# The benchmark's controllers: name → the overrides that choose it and its gains.
# Written by `contour tune` (diagrams/studies/tuning.py); the thesis's entries keep
# Table 3.2.2's gains. hybrid, impedance, admittance and parallel keep the gains of the
# previous tuning (24 log-uniform draws each on thesis_ch3 at accuracy 1e-4, their scores
# from then; every case they run is held at 3e-7 to a tight run by tests/test_accuracy.py); the feedforward entries (hybrid_*_tuned) are this session's
# tuning (Optuna TPE, 24 trials each, thesis_ch3 at 3e-7). Its own winners for the four
# controllers are not shipped: its parallel winner chatters on the disc with Γ of τ 12 %
# off a run at 1e-8, outside the accuracy test's tolerance. Score = RMS force error
# + 100 N/m · RMS e_s + 1 N/s · time off the wall after first contact.
controllers:
  hybrid_fuzzy:
    - "feedforward=!FuzzyTunerParameters {}"
  hybrid_constant:
    - "feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"
  hybrid_none:
    - "feedforward=!NoFeedforward {}"
  hybrid:  # score 1.4091
    - "controller=!HybridControllerParameters {}"
    - "feedforward=!FuzzyTunerParameters {}"
    - "controller.k_Pf=2.148375619065765"
    - "controller.k_Df=0.1177880217396835"
    - "controller.k_Pv=620.1605312034922"
    - "controller.k_Iv=642.7135341045135"
    - "controller.k_Dv=2.757005730638568"
  impedance:  # score 6.0283
    - "controller=!ImpedanceControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness_normal=14990.510795330028"
    - "controller.stiffness_tangent=4963.809122644346"
    - "controller.damping_normal=145.4142668426082"
    - "controller.damping_tangent=474.3567420356412"
  admittance:  # score 0.6275
    - "controller=!AdmittanceControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness=1291.0073134897525"
    - "controller.damping=649.16073446673"
    - "controller.force_proportional=1.665526628665313e-05"
    - "controller.force_integral=0.003103560456655565"
  parallel:  # score 0.3600
    - "controller=!ParallelControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness_tangent=8924.971558846137"
    - "controller.stiffness_normal=27.294133441462996"
    - "controller.damping=444.38319204191964"
    - "controller.force_proportional=1.0208160495974565"
    - "controller.force_integral=20.74559585217161"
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

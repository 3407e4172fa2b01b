# The benchmark's controllers: name → the overrides that choose it and its gains.
# Written by `contour tune` (diagrams/studies/tuning.py); the thesis's entries keep
# Table 3.2.2's gains, the others are the tuning's winners on the thesis line
# (thesis_ch3), score = RMS force error + 100 N/m · RMS e_s.
controllers:
  hybrid_fuzzy:
    - "feedforward=!FuzzyTunerParameters {}"
  hybrid_constant:
    - "feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"
  hybrid_none:
    - "feedforward=!NoFeedforward {}"
  hybrid_fuzzy_tuned:  # score 1.1851
    - "feedforward=!FuzzyTunerParameters {}"
    - "controller.k_Pf=2.148375619065765"
    - "controller.k_Df=0.1177880217396835"
    - "controller.k_Pv=620.1605312034922"
    - "controller.k_Iv=642.7135341045135"
    - "controller.k_Dv=2.757005730638568"
  impedance:  # score 5.5733
    - "controller=!ImpedanceControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness_normal=12577.08230626643"
    - "controller.stiffness_tangent=16433.809543821753"
    - "controller.damping_normal=17.7902256686164"
    - "controller.damping_tangent=644.9389996403007"
  admittance:  # score 0.0843
    - "controller=!AdmittanceControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness=39127.456932800094"
    - "controller.damping=40.15518136613513"
    - "controller.force_proportional=1.2100222843563319e-05"
    - "controller.force_integral=0.0010971979006100636"
  parallel:  # score 0.1680
    - "controller=!ParallelControllerParameters {}"
    - "feedforward=!NoFeedforward {}"
    - "controller.stiffness_tangent=8924.971558846137"
    - "controller.stiffness_normal=27.294133441462996"
    - "controller.damping=444.38319204191964"
    - "controller.force_proportional=1.0208160495974565"
    - "controller.force_integral=20.74559585217161"

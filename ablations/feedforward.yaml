# The thesis's own question: what does the feedforward term K_R·R do, and does fuzzy
# tuning beat constant gains? All variants are thesis_ch4 (calibrated friction and start
# pose) with only the feedforward source changed.
scenario: thesis_ch4
common: []
variants:
  constant_1.5: ["feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"]
  constant_1.0: ["feedforward=!ConstantGains {k_V: 1.0, k_F: 1.0}"]
  no_feedforward: ["feedforward=!NoFeedforward {}"]
  fuzzy: []
  fuzzy_forgetting: ["feedforward.chattering=!ForgettingChattering {factor: 0.999}"]

# The identification experiment of `contour identify --self-test` (docs/model.md §20.4):
# the thesis arm with joint friction, a joint-space multi-sine away from the wall, then
# a press on the thesis wall with a multi-sine normal force. The controller is the
# experiment (systems/excitation.py, loaded as a plug-in), not a force controller.
plugins: [contour_tracking.systems.excitation]
controller: !JointExcitationParameters {}
feedforward: !NoFeedforward {}
duration: 18.0  # s: 1 to the free pose, 6 of multi-sine, 1 to the wall, 10 pressing

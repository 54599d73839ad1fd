"""The questions asked of the model, built on the batches: the minimum pre-spin, calibration and
validation, sensitivity, the approach phase's rotor, the laboratory rig."""

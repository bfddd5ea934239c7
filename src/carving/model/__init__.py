"""The model API: parameters, scales, presets, runs and their results."""

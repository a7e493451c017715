"""Measured tests: the data format, replay of a test's commands through the model, comparison of
model and measurement, calibration of named parameters, and discovery of missing effects.

A test is a folder with ``test.yaml`` (what was driven where, and summary targets) and an
optional ``signals.csv`` (commands and measured channels on any time base); see
:mod:`skidsteer_env.measured.spec` and docs/MEASURED.md. Every run the
project writes is itself such a test.
"""

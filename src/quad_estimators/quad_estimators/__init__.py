"""Baseline estimators for the localisation bench (issue 22): fiducial.py (AprilTag 36h11) and its node."""

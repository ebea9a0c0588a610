"""Tests of mdhcal.calibration."""

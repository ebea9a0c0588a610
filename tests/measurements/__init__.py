"""Tests of mdhcal.measurements."""

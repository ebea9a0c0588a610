"""Tests of mdhcal.analysis."""

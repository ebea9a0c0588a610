"""Tests of mdhcal.report."""

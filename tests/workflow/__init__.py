"""Tests of mdhcal.workflow."""

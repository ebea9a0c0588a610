"""Tests of mdhcal.identification."""

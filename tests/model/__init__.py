"""Tests of mdhcal.model."""

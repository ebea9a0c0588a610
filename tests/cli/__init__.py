"""Tests of mdhcal.cli."""

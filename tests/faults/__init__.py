"""Hostile and broken input: one test module per class of defect (issue: trustworthy outputs)."""

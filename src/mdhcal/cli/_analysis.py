"""Moved: pose planning to :mod:`mdhcal.workflow.planning`, Table 8 to :mod:`mdhcal.workflow.error_sensitivity`.

These names remain for the modules of the command line that still import them from here.
"""

from __future__ import annotations

from ..workflow.error_sensitivity import sensitivity_report_html, workspace_sensitivity

__all__ = ["sensitivity_report_html", "workspace_sensitivity"]

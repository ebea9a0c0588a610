"""What a person looks at: the HTML report (:mod:`.html`) and the meshcat scenes (:mod:`.scene`).

The submodules are imported on demand: meshcat loads only when a scene is made
(the report draws its charts as SVG and needs no matplotlib). The names of
``__all__`` are there too, each loaded from its module when first asked for.
"""

from __future__ import annotations

from .._lazy import lazy_names

_HOMES = {
    "SceneSource": "calibration_scene",
    "make_scene": "calibration_scene",
    "scene_source": "calibration_scene",
    "write_run_scene": "calibration_scene",
    "write_scene_html": "calibration_scene",
    "ReportSource": "html",
    "table8_html": "html",
    "write_report": "html",
    "Scene": "scene",
    "VIEWER_HOST": "scene",
    "close_viewer": "scene",
    "open_viewer": "scene",
    "comparison_line": "summary",
    "cross_validation_line": "summary",
    "deflection_text": "summary",
    "held_explanation": "summary",
    "identifiability_text": "summary",
    "measurement_model_text": "summary",
    "metric_tables_text": "summary",
    "orientation_mm_deg": "summary",
    "orientation_score_text": "summary",
    "model_choice_text": "summary",
    "outlier_line": "summary",
    "outliers_comment_line": "summary",
    "parameters_text": "summary",
    "plan_scores_text": "summary",
    "thermal_mm_deg": "summary",
    "tracker_to_base_mm_deg": "summary",
    "validation_rmse_line": "summary",
    "is_loopback": "serving",
    "serve": "serving",
    "urdf_only_lines": "urdf_section",
    "urdf_only_section": "urdf_section",
}


__getattr__, __dir__ = lazy_names(__name__, _HOMES, globals())


__all__ = [
    "ReportSource",
    "Scene",
    "SceneSource",
    "VIEWER_HOST",
    "close_viewer",
    "comparison_line",
    "cross_validation_line",
    "deflection_text",
    "held_explanation",
    "identifiability_text",
    "is_loopback",
    "make_scene",
    "measurement_model_text",
    "metric_tables_text",
    "orientation_mm_deg",
    "orientation_score_text",
    "model_choice_text",
    "open_viewer",
    "outlier_line",
    "outliers_comment_line",
    "parameters_text",
    "plan_scores_text",
    "scene_source",
    "serve",
    "table8_html",
    "thermal_mm_deg",
    "tracker_to_base_mm_deg",
    "urdf_only_lines",
    "urdf_only_section",
    "validation_rmse_line",
    "write_report",
    "write_run_scene",
    "write_scene_html",
]

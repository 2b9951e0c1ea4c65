"""Motion prediction and error models (MODEL.md §2, §6)."""

from safezone.prediction.errors import (
    heading_bound,
    heading_error_pdf,
    speed_bound,
    speed_error_pdf,
)
from safezone.prediction.predictors import (
    Forecast,
    KalmanPredictor,
    WindowPredictor,
    circular_mean,
    make_predictor,
    predictor_names,
)

__all__ = [
    "Forecast",
    "KalmanPredictor",
    "WindowPredictor",
    "circular_mean",
    "heading_bound",
    "heading_error_pdf",
    "make_predictor",
    "predictor_names",
    "speed_bound",
    "speed_error_pdf",
]

"""rotorsweep: a Python client of the rotorsweep service.

Submit a sweep of the fractional-order-damped rub-impact Jeffcott rotor, wait for it with a
progress bar, and read its points and Poincare samples as pandas DataFrames::

    import rotorsweep
    client = rotorsweep.Client("http://127.0.0.1:8080", token="TOKEN")
    fig1 = client.submit(preset="fig1").wait(progress=True).samples_frame()

The guide is docs/python.md; the HTTP contract openapi.yaml.
"""

from .client import FINAL_STATES, Client, Job
from .errors import ApiError, JobTimeout, RotorsweepError
from .figures import Figure
from .results import Results
from .frames import (
    CONVERGENCE_COLUMNS,
    POINT_COLUMNS,
    SAMPLE_COLUMNS,
    points_from_csv,
    points_from_json,
    points_from_parquet,
    samples_from_csv,
    samples_from_json,
    samples_from_parquet,
    trajectory_frame,
)

__all__ = [
    "FINAL_STATES",
    "CONVERGENCE_COLUMNS",
    "POINT_COLUMNS",
    "SAMPLE_COLUMNS",
    "ApiError",
    "Client",
    "Figure",
    "Job",
    "JobTimeout",
    "Results",
    "RotorsweepError",
    "points_from_csv",
    "points_from_json",
    "points_from_parquet",
    "samples_from_csv",
    "samples_from_json",
    "samples_from_parquet",
    "trajectory_frame",
]

__version__ = "0.1.0"

"""Design studies of the DrivelineClunk FMU: parameter grids, Monte Carlo and
Latin hypercube samples of its clunk metrics, run on Dask."""

__version__ = "0.1.0"

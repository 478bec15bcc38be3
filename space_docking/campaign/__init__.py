"""Campaigns: many runs of one scenario (grid and Monte Carlo), on Dask, resumable.

``spec`` reads and validates a campaign spec and gives its cases; ``cases`` runs one
case (a pure function a Dask worker calls); ``results`` keeps one record per case and
the table; ``engine`` runs the cases on a LocalCluster or an existing scheduler;
``figures`` draws success rates and maps. Dask is needed by ``engine`` only.
"""
from space_docking.campaign.spec import Case, Spec, parse_spec, read_spec

__all__ = ["Case", "Spec", "parse_spec", "read_spec"]

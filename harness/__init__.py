"""The library: run the drill-string FMUs, hold their records, make campaigns of them.

The bottom layer of three (``harness`` <- ``estimators`` <- ``workflows``; tests/test_layers.py):
nothing here imports an estimator or the application. The public API:

- :class:`Record`, :class:`GroundTruth`, :func:`load_record`, :func:`load_run`: measured time
  series with metadata, and what only a simulation knows (``harness.record``).
- :func:`simulate`, :func:`simulate_with_truth`: one FMU run as a Record (``harness.simulation``).
- :func:`add_noise`, :class:`NoiseSpec`: white Gaussian noise at an SNR in dB (``harness.noise``).
- :class:`CoSimulation`, :class:`FmuBlock`, :class:`PassThrough`, :class:`Connection`: the
  co-simulation master (``harness.cosim``).
- :class:`Well`, :class:`Survey`, :class:`Section`: string geometry, survey and normal force
  from a record's parameters (``harness.well``).
- :class:`CampaignSpec` (``harness.campaign_spec``), :func:`run_campaign`, :class:`Campaign`:
  campaigns on dask.distributed (``harness.campaign``); :class:`CampaignFolder`: a campaign's
  output folder, its done, failed and pending runs (``harness.campaign_folder``);
  :func:`dask_client`: the client/cluster of a campaign (``harness.cluster``).
- :func:`read_well_file`, :class:`WellFile`: a well and its string from a TOML well file
  (``harness.well_file``, docs/well-file.md).
- :class:`WellPrior`, :func:`sample_wells`, :func:`write_well_sample`: random, physically
  sensible wells as well files (``harness.well_prior``, docs/well-prior.md).
- :func:`read_rig_data`, :func:`read_rig_segments`, :func:`write_rig_data`: rig data (CSV, LAS,
  Parquet, field units) in and out as records (``harness.rig_data``).
- ``harness.units``: RPM, GRAVITY and other factors, defined once; pint for user units.
"""

from .campaign import Campaign, CampaignSpec, CampaignSummary, RandomSampling, run_campaign
from .campaign_folder import CampaignFolder
from .cluster import dask_client
from .cosim import Block, Connection, CoSimulation, CosimResult, FmuBlock, PassThrough
from .fmu import FmuError, FmuRunner, get_runner
from .noise import NoiseSpec, add_noise, empirical_snr_db, noise_sigma
from .record import GroundTruth, Record, load_record, load_run, load_truth, save_record
from .simulation import simulate, simulate_with_truth
from .rig_data import RigData, RigDataError, read_rig_data, read_rig_segments, write_rig_data
from .well import Section, Survey, Well
from .well_file import WellFile, WellFileError, read_well_file
from .well_prior import DrawnWell, WellPrior
from .well_prior import sample as sample_wells
from .well_prior import write_sample as write_well_sample

__all__ = [
    "Block", "Campaign", "CampaignFolder", "CampaignSpec", "CampaignSummary", "Connection",
    "CoSimulation", "dask_client", "DrawnWell", "WellPrior", "sample_wells", "write_well_sample",
    "CosimResult", "FmuBlock", "FmuError", "FmuRunner", "GroundTruth", "NoiseSpec",
    "PassThrough", "RandomSampling", "Record", "RigData", "RigDataError", "Section", "Survey",
    "Well", "WellFile", "WellFileError", "add_noise", "empirical_snr_db", "get_runner",
    "load_record", "load_run", "load_truth", "noise_sigma", "read_rig_data", "read_rig_segments",
    "read_well_file", "run_campaign", "save_record", "simulate", "simulate_with_truth",
    "write_rig_data",
]

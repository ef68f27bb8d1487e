"""Crowd-experiment campaigns (paper §V): grid × stored crowds, local or on a Dask cluster."""

from steprot.campaign.execute import RunOutput, RunTask, execute_run, simulate_run
from steprot.campaign.records import RunKey, RunRecord
from steprot.campaign.runner import CampaignResult, at_robot_speed, campaign_keys, run_campaign
from steprot.campaign.store import CampaignMismatch, CampaignStore, atomic_write
from steprot.campaign.summary import GroupSummary, summarise, wilson_interval
from steprot.campaign.trajectory import Trajectory

__all__ = [
    "CampaignMismatch",
    "CampaignResult",
    "CampaignStore",
    "GroupSummary",
    "RunKey",
    "RunOutput",
    "RunRecord",
    "RunTask",
    "Trajectory",
    "at_robot_speed",
    "atomic_write",
    "campaign_keys",
    "execute_run",
    "run_campaign",
    "simulate_run",
    "summarise",
    "wilson_interval",
]

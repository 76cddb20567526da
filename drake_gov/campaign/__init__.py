"""Campaigns: thousands of governed runs on Dask, on a laptop or a cluster (optional extra).

``pip install "drake-gov[campaign]"`` brings dask[distributed], pandas and pyarrow.

- ``spec``: campaign files (CampaignSpec), their expansion to plain-dict runs.
- ``run``: run_campaign, run_one, the journal and Parquet output.
- ``report``: statistics and figures of a results table.
"""

from drake_gov.campaign.spec import CampaignError, CampaignSpec, expand, load_campaign


def run_campaign(spec, client=None, **options):
    """See drake_gov.campaign.run.run_campaign."""
    from drake_gov.campaign.run import run_campaign as run  # run.py needs the campaign extra

    return run(spec, client, **options)


__all__ = ["CampaignSpec", "CampaignError", "load_campaign", "expand", "run_campaign"]

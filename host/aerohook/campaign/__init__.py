"""Monte Carlo campaigns: many seeded runs of a scenario on a local process pool or a
Dask cluster, one record per run (DIR/runs.csv), a summary with the Wilson interval
(DIR/summary.json), plots, resume, and sweeps over vehicle / world quantities.

    from aerohook.campaign.engine import run_campaign
    from aerohook.campaign.spec import CampaignSpec
    run_campaign(CampaignSpec("pick_and_place", runs=100, vary={"wind": (0, 6)}), Path("out/mc"))

Sub-modules are imported where used: importing this package costs nothing.
"""

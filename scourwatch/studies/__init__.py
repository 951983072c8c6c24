"""Studies, campaigns and the traffic study: their runs, statistics, reports and provenance."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "StudyConfig": "study",
        "run_study": "study",
        "local_runner": "study",
        "dask_runner": "study",
        "save_results": "study",
        "load_results": "study",
        "decide": "decisions",
        "summary": "stats",
        "verdicts": "stats",
        "run_sweep": "sweep",
        "CampaignConfig": "campaign",
        "ScourEvent": "campaign",
        "run_campaign": "campaign",
        "study_campaigns": "campaign_study",
        "TrafficStudy": "traffic_study",
        "run_traffic_study": "traffic_study",
        "map_list": "parallel",
        "imap": "parallel",
        "LineProgress": "progress",
        "code_version": "provenance",
        "record": "provenance",
        "freshness": "provenance",
    },
)

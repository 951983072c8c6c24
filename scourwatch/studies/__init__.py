"""Studies, campaigns and the traffic study: their runs, statistics, reports and provenance."""

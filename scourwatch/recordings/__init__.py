"""Field data in: recordings in CSV, miniSEED, UFF 58 or TDMS → bags of the contract's raw topics."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "Recording": "assemble",
        "RecordingError": "errors",
        "recording_of": "assemble",
        "read_channels": "formats",
        "read_description": "to_bag",
        "write_bag": "to_bag",
    },
)

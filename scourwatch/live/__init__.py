"""Live tools: echo of the topics, the Foxglove bridge, spectra."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "topics": "echo",
        "alert_document": "echo",
        "FoxgloveBridge": "foxglove_bridge",
        "amplitude_spectrum": "spectrum",
    },
)

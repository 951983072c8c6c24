"""Planning a deployment: where the sensors go on a bridge and what they would see."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "Design": "sensors",
        "Placement": "sensors",
        "propose": "sensors",
    },
)

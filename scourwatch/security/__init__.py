"""Trusted hosts: the network's CA and keys, which key each node uses, Fast DDS TLS profiles."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "KeyDir": "keys",
        "KeysError": "keys",
        "Placement": "placement",
        "node_params": "placement",
        "joiner_env": "placement",
    },
)

"""Running the node graph: scenarios, the node commands, the supervisor and its monitor, soaks."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "Scenario": "scenario",
        "RunOptions": "nodes",
        "NodeProcess": "nodes",
        "node_commands": "nodes",
        "by_hand_script": "nodes",
        "run_graph": "launch",
        "RunResult": "monitor",
        "Monitor": "monitor",
        "Supervisor": "supervisor",
        "stop_nodes": "supervisor",
        "SoakReport": "soak",
        "run_soak": "soak",
        "soak_sweep": "soak",
    },
)

"""Running the node graph: scenarios, the node commands, the supervisor and its monitor, soaks."""

"""scourwatch's tests (pytest): unit/ mirrors the packages, graph/ runs the nodes, support/ is shared."""

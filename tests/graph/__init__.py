"""The node graph as real processes over DDS (and across network namespaces, TLS, colcon)."""

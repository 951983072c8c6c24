"""Live tools: echo of the topics, the Foxglove bridge, spectra."""

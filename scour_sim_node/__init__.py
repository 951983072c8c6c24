"""Vehicle–bridge–soil interaction model and the node that streams its sensor signals."""

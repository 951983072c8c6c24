"""Developer tools (not part of the product): README generation from artefacts, bridge trials, the
depth σ's scale read from tuning studies, the traffic test's figures on other seeds."""

"""Developer tools (not part of the product): README generation from artefacts, bridge trials."""

"""Locator node: free-vibration windows, modal tracking against a baseline, scour alerts."""

"""Finite-element model of the bridge on Winkler springs: elements, assembly, scour, modes."""

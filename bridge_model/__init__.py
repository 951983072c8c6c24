"""The bridge both the world and the owner share: typed model config, the FE model, scour, modes.

The simulator builds its true bridge from it and the locator its design model; neither node
package imports the other.
"""

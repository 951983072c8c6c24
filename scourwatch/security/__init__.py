"""Trusted hosts: the network's CA and keys, which key each node uses, Fast DDS TLS profiles."""

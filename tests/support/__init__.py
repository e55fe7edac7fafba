"""Helpers the tests share: log writers, simulated flights, the fuzz corpus, kernel and C support."""

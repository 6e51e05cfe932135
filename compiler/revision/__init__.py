"""Revision of the environment's deadlock assumptions (Algorithm 1, Sect. 4.2) and their explanations
(docs/deadlock.md)."""

"""rmc, the Reactive Mission Compiler.

Turns a multi-robot mission (RML) and a map into a GR(1) specification, a synthesized strategy and a
collision-free controller package (DeCastro et al., ISRR 2015).
"""

__version__ = "0.1.0"

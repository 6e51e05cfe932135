"""Grammar files of RML (package data, loaded by rmc.compiler.frontend.parser)."""

"""The back end: the controller package written from a revised spec and its strategy (docs/controller.md)."""

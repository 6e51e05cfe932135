"""The online half of rmc: geometry, executor and local planner. Never imports rmc.compiler."""

"""The multi-robot simulator: worlds as data, exact sector lidar, unicycle robots,
the paper's two-layer control stack (FLC1 per robot, FLC2 across the team),
the hand-coded baseline of Fig 8, and a population entry point for the tuner.

    from fzc.sim import load_world, Controllers, run_episode, run_population
    world = load_world("worlds/phase3.toml")
    ctl = Controllers.from_dir("rules")
    res = run_episode(world, ctl)               # EpisodeResult (trajectories, JSON)
    pop = run_population(world, ctl, Thetas, "flc2")   # PopulationResult arrays

Modules: world (+ reader, toml_lines, world_check, generate) load worlds;
geometry and arrays turn them into what the compiled code reads; lidar,
robots, coordinator and baseline are the numba building blocks; episode is
the compiled loop (a template bound to the kernels by scenario); results
shape what comes back; cli holds the `sim` and `plot` commands.
"""

from .results import EpisodeResult, PopulationResult, RobotResult
from .scenario import Controllers, Options, run_episode, run_population
from .world import World, load_world, parse_world

__all__ = ["load_world", "parse_world", "World", "Controllers", "Options", "run_episode",
           "run_population", "EpisodeResult", "PopulationResult", "RobotResult"]

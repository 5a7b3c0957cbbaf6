"""Parsed TOML -> `World`: every table's keys read, typed and checked.

Kept apart from world.py (the data model) so the model reads in one screen.
Geometric checks (degenerate polygons, starts inside obstacles or outside
the box) follow once the obstacles, generated clutter included, are known.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

from ..errors import did_you_mean
from . import geometry as geo
from .coordinator import ALPHA_HI  # FLC2's fastest speed factor
from .reader import Source, Table
from .world import Clutter, Lidar, Motion, Obstacle, Robot, Scenario, World

MAX_STEPS = 1_000_000  # the per-step tables (targets, motions, noise) are built up front
MAX_CLUTTER, MAX_VERTICES, MAX_RAYS = 10_000, 64, 4096
MAX_POLYGON_POINTS = 20_000  # a drawn polygon's: checking it is simple grows as the square
_TOP = ("world", "robot", "lidar", "obstacle", "generate", "scenario")
APPROACHES = ("point", "lanes")  # [scenario] approach
_OBSTACLE_KEYS = ("type", "points", "center", "radius", "a", "b", "velocity", "waypoints",
                  "speed")


# the keys of each table (for the hint when one is written above every table)
_KEYS_OF = {"world": ("name", "size", "dt", "max_steps", "seed"),
            "robot": ("radius", "speed", "omega_max"),
            "lidar": ("range", "fov", "sectors", "noise_std", "model", "rays_per_sector",
                      "see_robots")}


def build(data: dict, src: Source, seed: Optional[int]) -> World:
    root = Table(src, data, "", label="the file")
    for k in data:
        if k not in _TOP:
            if not isinstance(data[k], dict) and not (
                    isinstance(data[k], list) and data[k] and isinstance(data[k][0], dict)):
                # `seed = 5` above every table: a key, not a table; say whose it is
                home = [t for t, keys in (*_KEYS_OF.items(), ("scenario", SCENARIO_KEYS))
                        if k in keys]
                raise src.error(f"'{k}' is outside every table", src.lines.key("", 0, k)
                                or src.lines.table(k),
                                f"put it under [{home[0]}]" if home else
                                "keys go under a table: " + ", ".join(f"[{t}]" for t in _TOP))
            raise src.error(f"unknown table [{k}]", src.lines.table(k) or src.lines.key("", 0, k),
                            did_you_mean(k, _TOP))
    root.done(_TOP)

    w = Table(src, data.get("world", {}), "world")
    name = w.string("name", "world")
    size = w.vec("size", 2, (500.0, 500.0), what="[width, height] in m")
    for i, v in enumerate(size):
        if v <= 0:
            raise w.fail("size", f"must be positive, got {v:g}", (i,))
    dt = w.num("dt", 0.5, lo=0, lo_open=True, unit="s")
    max_steps = w.num("max_steps", 1500, lo=1, hi=MAX_STEPS, integer=True)
    wseed = w.num("seed", 0, lo=0, integer=True)
    w.done()
    seed = wseed if seed is None else int(seed)

    r = Table(src, data.get("robot", {}), "robot")
    robot = Robot(radius=r.num("radius", 0.5, lo=0, lo_open=True, unit="m"),
                  speed=r.num("speed", 1.0, lo=0, lo_open=True, unit="m/s"),
                  omega_max=r.num("omega_max", Robot.omega_max, lo=0, lo_open=True,
                                  unit="rad/s"))
    r.done()

    lt = Table(src, data.get("lidar", {}), "lidar")
    lidar = _lidar(lt)
    warnings = _check_step(src, w, r, lt, dt, robot, lidar)
    obstacles = [_obstacle(Table(src, o, "obstacle", i, f"[[obstacle]] {i + 1}"))
                 for i, o in enumerate(_array(src, data, "obstacle"))]
    clutter = [_clutter(Table(src, g, "generate", i, f"[[generate]] {i + 1}"), size)
               for i, g in enumerate(_array(src, data, "generate"))]
    if "scenario" not in data:
        raise src.error("missing table [scenario] (target and starts)", 1)
    scenario = _scenario(Table(src, data["scenario"], "scenario", keys=SCENARIO_KEYS),
                         max_steps, size)

    world = World(name=name, size=size, scenario=scenario, dt=dt, max_steps=max_steps,
                  seed=seed, robot=robot, lidar=lidar, obstacles=tuple(obstacles),
                  clutter=tuple(clutter), warnings=warnings)
    if clutter:
        from .generate import generate

        world = generate(world, src)
    warned = _check_places(world, src) + _check_lanes(src, world)
    return replace(world, warnings=world.warnings + warned) if warned else world


def _check_step(src: Source, w: Table, r: Table, lt: Table, dt: float, robot: Robot,
                lidar: Lidar):
    """One step at FLC2's top speed (1.5 v0 dt): refused when longer than the lidar's
    range (the robot would move further than it sees), a warning when at least the
    robot's diameter (robots and thin walls can pass through each other unseen). The
    message is at the key written: dt or speed (the one further from its default),
    else the lidar's range or the robot's radius, which the file set alone."""
    step = ALPHA_HI * robot.speed * dt
    # blame the key written further from its default
    t = r if r.has("speed") and (not w.has("dt") or robot.speed >= dt / 0.5) else w
    key = "speed" if t is r else "dt"
    moved = w.has("dt") or r.has("speed")
    what = (f"one step at the top speed ({ALPHA_HI:g} x {robot.speed:g} m/s x {dt:g} s = "
            f"{step:.3g} m)")
    if step > lidar.range:
        if not moved and lt.has("range"):
            t, key = lt, "range"
        raise t.fail(key, f"{what} is longer than the lidar's range ({lidar.range:g} m): "
                          f"the robots would move further than they see",
                     hint="a smaller dt or speed" + (", or a longer range" if key == "range"
                                                     else ""))
    if step >= 2 * robot.radius:
        if not moved and r.has("radius"):
            t, key = r, "radius"
        return (replace(t.fail(key, f"{what} is at least the robot's diameter "
                                    f"({2 * robot.radius:g} m): robots and thin obstacles "
                                    f"can pass through each other between steps",
                               hint="a smaller dt or speed" + (
                                   ", or a larger radius" if key == "radius" else "")
                               ).diagnostics[0],
                        severity="warning"),)
    return ()


def _array(src: Source, data: dict, key: str) -> list:
    v = data.get(key, [])
    if not isinstance(v, list):
        raise src.error(f"[{key}] must be an array of tables: write [[{key}]]",
                        src.lines.table(key) or src.lines.find_key("", 0, key) or 1)
    return v


def _lidar(t: Table) -> Lidar:
    lidar = Lidar(range=t.num("range", 80.0, lo=0, lo_open=True, unit="m"),
                  fov=t.num("fov", 180.0, lo=0, lo_open=True, hi=360, unit="deg"),
                  sectors=t.num("sectors", 7, lo=1, hi=360, integer=True),
                  model=t.choice("model", ("exact", "rays"), "exact"),
                  rays_per_sector=t.num("rays_per_sector", 32, lo=1, hi=MAX_RAYS, integer=True),
                  noise_std=t.num("noise_std", 0.0, lo=0, unit="m"),
                  see_robots=t.boolean("see_robots", True))
    if lidar.fov / lidar.sectors >= 180:
        raise t.fail("sectors", f"each sector must be narrower than 180 deg "
                                f"(fov {lidar.fov:g} / {lidar.sectors} sectors)")
    t.done()
    return lidar


def _motion(t: Table) -> Optional[Motion]:
    if t.has("velocity") and t.has("waypoints"):
        raise t.fail("waypoints", "give either velocity or waypoints, not both")
    if t.has("velocity"):
        if t.has("speed"):
            raise t.fail("speed", "speed goes with waypoints (velocity already sets it)")
        return Motion(velocity=t.vec("velocity", 2, what="[vx, vy] in m/s"))
    if t.has("waypoints"):
        pts = t.points("waypoints", 2, 1)
        return Motion(waypoints=pts, speed=t.num("speed", lo=0, lo_open=True, unit="m/s"))
    if t.has("speed"):
        raise t.fail("speed", "speed needs waypoints")
    return None


def _obstacle(t: Table) -> Obstacle:
    kind = t.choice("type", ("polygon", "circle", "segment"))
    line = t.line(None)
    motion = _motion(t)
    if kind == "polygon":
        pts = t.points("points", 2, 3)
        if len(pts) > MAX_POLYGON_POINTS:
            raise t.fail("points", f"a polygon has at most {MAX_POLYGON_POINTS} points, "
                                   f"got {len(pts)}",
                         hint="simplify the outline, or split it into several polygons")
        problem = geo.polygon_problem(pts)
        if problem:
            where, msg = problem
            raise t.fail("points", f"degenerate polygon: {msg}", (where,) if where >= 0 else ())
        ob = Obstacle("polygon", pts, motion=motion, line=line)
    elif kind == "circle":
        c = t.vec("center", 2, what="[x, y]")
        ob = Obstacle("circle", center=c, radius=t.num("radius", lo=0, lo_open=True, unit="m"),
                      motion=motion, line=line)
    else:
        a, b = t.vec("a", 2, what="[x, y]"), t.vec("b", 2, what="[x, y]")
        if a == b:
            raise t.fail("b", "degenerate segment: a and b are the same point")
        ob = Obstacle("segment", (a, b), motion=motion, line=line)
    for k in t.data:
        if k in _OBSTACLE_KEYS and k not in t._used:
            raise t.fail(k, f"'{k}' does not apply to a {kind} obstacle")
    t.done()
    return ob


def _clutter(t: Table, size) -> Clutter:
    count = t.num("count", lo=1, hi=MAX_CLUTTER, integer=True)
    rad = t.vec("radius", 2, (5.0, 15.0), what="[lo, hi] in m")
    if not 0 < rad[0] <= rad[1]:
        raise t.fail("radius", f"needs 0 < lo <= hi, got [{rad[0]:g}, {rad[1]:g}]")
    nv = t.vec("vertices", 2, (3, 8), integer=True, what="[lo, hi] integers")
    if not 3 <= nv[0] <= nv[1] <= MAX_VERTICES:
        raise t.fail("vertices", f"needs 3 <= lo <= hi <= {MAX_VERTICES}, "
                                 f"got [{nv[0]}, {nv[1]}]")
    region = t.vec("region", 4, None, what="[x0, y0, x1, y1] in m")
    if region is not None and not (region[0] < region[2] and region[1] < region[3]):
        raise t.fail("region", "needs x0 < x1 and y0 < y1")
    if region is not None and (region[2] <= 0 or region[3] <= 0 or region[0] >= size[0]
                               or region[1] >= size[1]):
        raise t.fail("region", f"lies outside the box [0, {size[0]:g}] x [0, {size[1]:g}]: "
                               "no obstacle can be placed in it")
    shape = t.choice("shape", ("polygon", "circle"), "polygon")
    if shape == "circle" and t.has("vertices"):
        raise t.fail("vertices", "'vertices' does not apply to circle clutter")
    c = Clutter(count=count, radius=rad, vertices=nv, region=region, shape=shape,
                gap=t.num("gap", 2.0, lo=0, unit="m"),
                clearance=t.num("clearance", 10.0, lo=0, unit="m"), line=t.line(None))
    t.done()
    return c


SCENARIO_KEYS = ("target", "d_miss", "starts", "retarget", "approach", "lane_ring", "lane_gap",
                 "lane_hold", "lane_wait")


def _scenario(t: Table, max_steps: int, size) -> Scenario:
    target = t.vec("target", 2, what="[x, y] in m")
    d_miss = t.num("d_miss", 5.0, lo=0, lo_open=True, unit="m")
    if d_miss > math.hypot(*size):
        raise t.fail("d_miss", f"the arrival circle ({d_miss:g} m) is wider than the box's "
                               f"diagonal ({math.hypot(*size):.4g} m): every robot has "
                               "arrived before it moves")
    starts = t.points("starts", 3, 1)
    retarget = []
    rts = t.raw("retarget", [])
    if not isinstance(rts, list):
        raise t.fail("retarget", "must be an array of tables: write [[scenario.retarget]]")
    last = 0
    for i, e in enumerate(rts):
        rt = Table(t.src, e, "scenario.retarget", i, f"[[scenario.retarget]] {i + 1}")
        step = rt.num("step", lo=1, hi=max_steps, integer=True)
        if step <= last:
            raise rt.fail("step", f"steps must increase (previous {last}, got {step})")
        retarget.append((step, rt.vec("target", 2, what="[x, y] in m")))
        rt.done()
        last = step
    approach = t.choice("approach", APPROACHES, "point")
    lane_ring = t.num("lane_ring", Scenario.lane_ring, lo=0, lo_open=True, unit="m")
    lane_gap = t.num("lane_gap", Scenario.lane_gap, lo=0, unit="m")
    lane_hold = t.num("lane_hold", Scenario.lane_hold, lo=0, unit="m")  # 0: no hold
    lane_wait = t.num("lane_wait", Scenario.lane_wait, lo=0, hi=max_steps, integer=True)
    if t.has("lane_wait") and not t.has("lane_hold"):
        raise t.fail("lane_wait", "'lane_wait' goes with lane_hold")
    if approach != "lanes":
        for k in ("lane_ring", "lane_gap", "lane_hold"):
            if t.has(k):
                raise t.fail(k, f"'{k}' goes with approach = \"lanes\"")
    elif lane_ring <= d_miss:
        raise t.fail("lane_ring" if t.has("lane_ring") else "d_miss",
                     f"the lanes' ring ({lane_ring:g} m) must be wider than the arrival "
                     f"circle (d_miss {d_miss:g} m)")
    elif lane_ring > math.hypot(*size):
        raise t.fail("lane_ring", f"the lanes' ring ({lane_ring:g} m) is wider than the "
                                  f"box's diagonal ({math.hypot(*size):.4g} m)")
    elif lane_hold and not d_miss < lane_hold < lane_ring:
        raise t.fail("lane_hold", f"lane_hold ({lane_hold:g} m) must lie between d_miss "
                                  f"({d_miss:g} m) and lane_ring ({lane_ring:g} m): robots "
                                  f"wait in their lanes, inside the ring")
    t.done()
    return Scenario(target=target, starts=starts, d_miss=d_miss, retarget=tuple(retarget),
                    approach=approach, lane_ring=lane_ring, lane_gap=lane_gap,
                    lane_hold=lane_hold, lane_wait=int(lane_wait))


def lanes_turn_floor(world: World) -> float:
    """The narrowest ring the lanes work with: d_miss plus the turning radius at the
    top speed (1.5 v0 / omega_max). Tighter, a robot spirals instead of following the
    ring to its lane."""
    rb = world.robot
    return world.scenario.d_miss + ALPHA_HI * rb.speed / rb.omega_max


def lanes_warnings(world: World) -> tuple:
    """(message, hint, key) of each thing about the world's lanes that warns: a ring too
    tight to go round (key lane_ring)."""
    sc = world.scenario
    if sc.approach != "lanes":
        return ()
    out = []
    floor = lanes_turn_floor(world)
    if sc.lane_ring < floor:
        out.append((f"[scenario] lane_ring {sc.lane_ring:g} m is less than d_miss plus the "
                    f"turning radius at the top speed ({floor:.3g} m): robots may not follow "
                    f"the ring to their lanes", f"lane_ring = {math.ceil(floor)} or more",
                    "lane_ring"))
    return tuple(out)


def with_approach(world: World, approach: Optional[str] = None,
                  hold: Optional[float] = None, see_robots: Optional[bool] = None) -> World:
    """The world with [scenario] approach, lane_hold and/or [lidar] see_robots replaced
    (`fzc sim --approach`, `--lane-hold`, `--see-robots`), checked as the keys would
    be: the lane ring wider than d_miss, the hold between them, with lanes only. Its
    warnings are then what lanes_warnings finds now: those that no longer hold are
    dropped, and one the world has already is not added again."""
    from ..errors import Diagnostic, FzError

    sc = world.scenario
    approach = sc.approach if approach is None else approach
    if approach not in APPROACHES:
        raise FzError(f"approach is one of {', '.join(APPROACHES)}, not {approach!r}")
    if approach == "lanes" and sc.lane_ring <= sc.d_miss:
        raise FzError(Diagnostic(
            f"approach lanes: the lanes' ring ({sc.lane_ring:g} m) must be wider than the "
            f"arrival circle (d_miss {sc.d_miss:g} m); set [scenario] lane_ring", world.path))
    if approach != "lanes":
        hold = 0.0 if hold is None else hold
        if hold:
            raise FzError(Diagnostic("lane hold: robots wait in their lanes, so it needs "
                                     "approach lanes (--approach lanes)", world.path))
    elif hold is None:
        hold = sc.lane_hold
    elif hold and not sc.d_miss < hold < sc.lane_ring:
        raise FzError(Diagnostic(
            f"lane hold {hold:g} m must lie between d_miss ({sc.d_miss:g} m) and "
            f"lane_ring ({sc.lane_ring:g} m)", world.path))
    out = replace(world, scenario=replace(sc, approach=approach, lane_hold=float(hold)))
    if see_robots is not None:
        out = replace(out, lidar=replace(out.lidar, see_robots=bool(see_robots)))
    now = lanes_warnings(out)
    stale = {m for m, _, _ in lanes_warnings(world)} - {m for m, _, _ in now}
    kept = tuple(d for d in world.warnings if d.message not in stale)
    had = {d.message for d in kept}
    new = tuple(Diagnostic(m, world.path, severity="warning", hint=h)
                for m, h, _ in now if m not in had)
    return replace(out, warnings=kept + new)


def _check_lanes(src: Source, world: World) -> tuple:
    out = []
    for message, hint, key in lanes_warnings(world):
        line = src.lines.key("scenario", 0, key) or src.lines.key("scenario", 0, "approach")
        out.append(replace(src.error(message, line).diagnostics[0], severity="warning",
                           hint=hint))
    return tuple(out)


def _check_places(world: World, src: Source) -> tuple:
    """Targets in the box; every start's disc in the box, clear of obstacles and robots.
    Returns the warnings: fixed obstacles wholly outside the box (harmless, but most
    likely a typo, so said rather than refused)."""
    warned = []
    W, H = world.size
    sc, r = world.scenario, world.robot.radius
    lines = src.lines
    targets = [(sc.target, lines.key("scenario", 0, "target"), "[scenario] target")]
    targets += [(p, lines.key("scenario.retarget", i, "target"),
                 f"[[scenario.retarget]] {i + 1} target") for i, (_, p) in enumerate(sc.retarget)]
    for i, ob in enumerate(world.obstacles):
        if ob.motion is None and ob.line:
            if ob.kind == "circle":
                (cx, cy), rr = ob.center, ob.radius
                x0, y0, x1, y1 = cx - rr, cy - rr, cx + rr, cy + rr
            else:
                xs, ys = [p[0] for p in ob.points], [p[1] for p in ob.points]
                x0, y0, x1, y1 = min(xs), min(ys), max(xs), max(ys)
            if x1 < 0 or y1 < 0 or x0 > W or y0 > H:
                e = src.error(f"[[obstacle]] {i + 1}: a fixed {ob.kind} obstacle wholly "
                              f"outside the box [0, {W:g}] x [0, {H:g}] (nothing can meet "
                              f"it: a typo?)", ob.line)
                warned.append(replace(e.diagnostics[0], severity="warning"))
    for (x, y), line, what in targets:
        if not (0 <= x <= W and 0 <= y <= H):
            raise src.error(f"{what} ({x:g}, {y:g}) is outside the box "
                            f"[0, {W:g}] x [0, {H:g}]", line)
        for ob in world.obstacles:
            if (ob.motion is None and ob.kind != "segment"
                    and geo.obstacle_distance(ob, x, y) <= 0):
                src_line = f" (line {ob.line})" if ob.line else " (generated)"
                raise src.error(f"{what} ({x:g}, {y:g}) is inside a fixed "
                                f"{ob.kind} obstacle{src_line}: no robot can reach it "
                                f"without going through the obstacle", line)
    for i, (x, y, _) in enumerate(sc.starts):
        line = lines.element("scenario", 0, "starts", (i,))
        label = f"[scenario] starts: start {i + 1} ({x:g}, {y:g})"
        if not (r <= x <= W - r and r <= y <= H - r):
            raise src.error(f"{label} is outside the box (the robot's {r:g} m disc must "
                            f"fit in [0, {W:g}] x [0, {H:g}])", line)
        for ob in world.obstacles:
            d = geo.obstacle_distance(ob, x, y)
            if d < r:
                what = "inside" if d <= 0 else f"{d:.3g} m from (closer than the radius {r:g} m)"
                src_line = f" (line {ob.line})" if ob.line else " (generated)"
                raise src.error(f"{label} is {what} a {ob.kind} obstacle{src_line}", line)
        for j in range(i):
            xj, yj, _ = sc.starts[j]
            if math.hypot(x - xj, y - yj) < 2 * r:
                raise src.error(f"{label} overlaps start {j + 1}", line)
    return tuple(warned)

"""World Generator: natural environments — terrain, cloud decks, cumulus, water, weather — as
sparse voxel volumes mixed with geometry, rendered by a hybrid ray tracer / volume ray caster
and simulated by a small cloud-resolving model.

    import worldgen
    scene = worldgen.Scene.load("scenes/default.toml")     # or Scene.from_dict({...}) / from_toml(text)
    world = worldgen.bake(scene)                           # every volume in memory
    crop = world.dense("valley")                           # numpy density/type/material + bounds
    image = worldgen.render(scene, width=320, height=180)  # float32 (h, w, 3), linear radiance
    worldgen.build(scene, "out")                           # OUT/<volume>.vdb, as `worldgen build`
    crop = worldgen.read_dense("out/valley.vdb")           # a built volume read back, or a bricked
                                                           # one's out/<volume>/bricks.toml as one volume

Bad input raises worldgen.InputError carrying the command line's message (file, key path,
allowed range) and .file / .key where known.
"""
from ._worldgen import (  # noqa: F401
    BudgetError,
    Cancelled,
    InputError,
    Scene,
    World,
    bake,
    build,
    model,
    noise,
    read_dense,
    render,
    render_frame,
    simulate,
    thermo,
)

__all__ = ["BudgetError", "Cancelled", "InputError", "Scene", "World", "bake", "build", "model", "noise", "read_dense", "render", "render_frame", "simulate", "thermo"]
__version__ = "0.1.0"

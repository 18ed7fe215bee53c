"""The calibrated settings of the worlds: seasons, conditions and the three presets.

:data:`PRESETS` holds, per preset, its conditions (lighting, weather, season, camera
pose and the fraction of objects a traverse misses), its frame tolerance and its camera
step. The condition values were fitted by ``benchmarks/calibrate_world.py`` (the default
extractor's single-reference Recall@1 against the paper's NetVLAD matrices); they are
part of every world's cache key, so a change here renders new worlds.
"""

from __future__ import annotations

from .canvas import M_CONIFER, M_FOLIAGE, M_GRASS, M_HILL, M_SNOWCAP

# Seasonal palettes: material -> list of RGB variants (picked per object by its id) ----
_SEASONS = {
    "spring": {
        M_FOLIAGE: [(150, 175, 95), (170, 185, 110), (125, 150, 85), (140, 160, 90)],
        M_CONIFER: [(50, 95, 55), (60, 105, 60)],
        M_GRASS: [(150, 145, 85), (140, 130, 80)],
        M_HILL: [(120, 120, 105)],
        M_SNOWCAP: [(225, 230, 235)],
    },
    "summer": {
        M_FOLIAGE: [(60, 115, 40), (75, 130, 45), (50, 100, 35), (85, 135, 55)],
        M_CONIFER: [(35, 80, 45), (45, 90, 50)],
        M_GRASS: [(85, 140, 50), (95, 150, 55)],
        M_HILL: [(75, 105, 80)],
        M_SNOWCAP: [(120, 125, 120)],
    },
    "early_fall": {
        M_FOLIAGE: [(80, 125, 45), (170, 160, 60), (95, 130, 50), (200, 150, 50)],
        M_CONIFER: [(40, 80, 45), (45, 88, 50)],
        M_GRASS: [(125, 140, 65)],
        M_HILL: [(100, 110, 80)],
        M_SNOWCAP: [(150, 150, 145)],
    },
    "fall": {
        M_FOLIAGE: [(200, 110, 35), (180, 50, 30), (215, 175, 50), (150, 90, 40)],
        M_CONIFER: [(40, 75, 45), (50, 85, 50)],
        M_GRASS: [(150, 140, 75), (140, 125, 70)],
        M_HILL: [(120, 105, 80)],
        M_SNOWCAP: [(215, 220, 225)],
    },
    "late_fall": {
        M_FOLIAGE: [(120, 80, 45), (100, 70, 40), (140, 95, 50)],
        M_CONIFER: [(35, 65, 40), (40, 70, 45)],
        M_GRASS: [(105, 100, 65), (95, 90, 60)],
        M_HILL: [(90, 90, 80)],
        M_SNOWCAP: [(210, 214, 220)],
    },
    "winter": {
        M_FOLIAGE: [(90, 80, 70)],
        M_CONIFER: [(30, 55, 40), (35, 60, 45)],
        M_GRASS: [(235, 238, 245)],
        M_HILL: [(225, 230, 238)],
        M_SNOWCAP: [(240, 243, 248)],
    },
}
# fraction of deciduous trees that are bare, per season
_BARE = {
    "spring": 0.6,
    "summer": 0.0,
    "early_fall": 0.0,
    "fall": 0.1,
    "late_fall": 0.5,
    "winter": 1.0,
}
_SNOW = {"winter"}


def _cond(**kw) -> dict:
    base = dict(
        season="summer",
        gain=1.0,
        tint=(1.0, 1.0, 1.0),
        sky=((100, 150, 215), (185, 208, 235)),
        clouds=0.3,
        cloud_col=(245, 245, 250),
        lights=0.0,
        lamps=0.0,
        fog=0.0,
        fog_col=(190, 192, 198),
        rain=0.0,
        wet=False,
        drops=0,
        noise=2.0,
        blur=0.0,
        contrast=1.0,
        saturation=1.0,
        headlight=False,
        glare=None,
        snowfall=0.0,
        shading=0.08,
        car_lights=0.0,
        gamma=1.0,
        motion=0,
        pose_scale=0.0,
        pose_dy=0.0,
        pose_roll=0.0,
        pose_shift=0.0,
        change=0.0,
    )
    unknown = set(kw) - set(base)
    if unknown:  # pragma: no cover - programming error
        raise KeyError(f"unknown condition keys {unknown}")
    base.update(kw)
    return base


_URBAN = {
    "sunny": _cond(
        gain=1.12,
        tint=(1.06, 1.0, 0.9),
        clouds=0.15,
        contrast=1.15,
        shading=0.22,
        saturation=1.1,
        change=0.2,
    ),
    "overcast": _cond(
        gain=0.85,
        tint=(0.97, 0.99, 1.03),
        sky=((165, 170, 180), (205, 208, 212)),
        clouds=0.9,
        cloud_col=(188, 190, 195),
        contrast=0.9,
        saturation=0.85,
        shading=0.06,
        change=0.1,
    ),
    "overcast2": _cond(
        gain=0.8,
        sky=((150, 156, 166), (196, 199, 205)),
        clouds=0.8,
        cloud_col=(175, 178, 184),
        contrast=0.88,
        saturation=0.8,
        fog=0.12,
        shading=0.05,
        change=0.15,
    ),
    "dusk": _cond(
        gain=0.035,
        tint=(1.05, 0.9, 0.85),
        sky=((8, 10, 25), (40, 30, 30)),
        clouds=0.35,
        cloud_col=(205, 120, 110),
        lights=0.3,
        lamps=1.3,
        noise=8.0,
        car_lights=2.0,
        shading=0.1,
        saturation=0.75,
        blur=0.6,
        motion=6,
        change=0.25,
    ),
    "night": _cond(
        gain=0.03,
        tint=(0.9, 0.9, 1.15),
        sky=((4, 6, 16), (14, 12, 16)),
        clouds=0.0,
        lights=0.2,
        lamps=1.3,
        noise=9.0,
        contrast=1.1,
        saturation=0.7,
        car_lights=2.5,
        shading=0.0,
        blur=0.6,
        motion=7,
        change=0.15,
    ),
    "rain": _cond(
        gain=0.6,
        tint=(0.92, 0.96, 1.02),
        sky=((105, 110, 120), (140, 144, 150)),
        clouds=0.9,
        cloud_col=(120, 124, 130),
        rain=1.0,
        wet=True,
        drops=6,
        blur=1.0,
        contrast=0.7,
        saturation=0.7,
        noise=3.0,
        fog=0.18,
        car_lights=0.2,
        lamps=0.0,
        shading=0.03,
        change=0.12,
    ),
}
_RAILWAY = {
    "spring": _cond(
        season="spring",
        gain=1.0,
        tint=(1.0, 1.0, 1.06),
        sky=((120, 165, 220), (200, 215, 235)),
        clouds=0.45,
        contrast=1.0,
        saturation=0.75,
        fog=0.2,
        shading=0.1,
        pose_scale=0.05,
        change=0.52,
    ),
    "summer": _cond(
        season="summer",
        gain=1.1,
        tint=(1.05, 1.0, 0.92),
        clouds=0.2,
        contrast=1.1,
        saturation=1.1,
        shading=0.18,
        change=0.3,
    ),
    "fall": _cond(
        season="early_fall",
        gain=0.95,
        tint=(1.02, 0.98, 0.95),
        sky=((110, 155, 215), (190, 210, 232)),
        clouds=0.45,
        cloud_col=(235, 235, 240),
        contrast=1.0,
        shading=0.1,
        change=0.38,
    ),
    "winter": _cond(
        season="winter",
        gain=0.95,
        tint=(0.96, 0.99, 1.05),
        sky=((185, 190, 200), (220, 223, 228)),
        clouds=0.6,
        cloud_col=(210, 212, 216),
        contrast=0.6,
        saturation=0.6,
        snowfall=1.2,
        fog=0.3,
        shading=0.04,
        pose_dy=4.0,
        change=0.08,
    ),
}
_FOREST = {
    "dry": _cond(
        season="summer",
        gain=1.1,
        tint=(1.05, 1.0, 0.9),
        clouds=0.2,
        contrast=1.12,
        shading=0.2,
        change=0.6,
    ),
    "dusk": _cond(
        season="summer",
        gain=0.5,
        tint=(1.1, 0.92, 0.8),
        sky=((45, 45, 100), (240, 140, 75)),
        clouds=0.3,
        cloud_col=(200, 125, 110),
        glare=(0.2, 0.3),
        noise=3.5,
        shading=0.08,
        change=0.075,
    ),
    "jan": _cond(
        season="winter",
        gain=0.9,
        sky=((180, 186, 196), (215, 218, 224)),
        clouds=0.7,
        cloud_col=(205, 207, 212),
        contrast=0.85,
        saturation=0.6,
        snowfall=0.25,
        shading=0.04,
        change=0.38,
    ),
    "nov": _cond(
        season="late_fall",
        gain=0.66,
        tint=(0.96, 0.98, 1.02),
        sky=((135, 140, 150), (175, 178, 184)),
        clouds=0.9,
        cloud_col=(150, 153, 160),
        wet=True,
        fog=0.12,
        contrast=0.88,
        saturation=0.75,
        shading=0.03,
        change=0.53,
    ),
    "sept": _cond(
        season="early_fall",
        gain=0.95,
        tint=(1.03, 1.0, 0.95),
        clouds=0.4,
        contrast=1.0,
        shading=0.12,
        change=0.66,
    ),
    "wet": _cond(
        season="summer",
        gain=0.55,
        tint=(0.94, 0.97, 1.02),
        sky=((120, 125, 135), (160, 164, 170)),
        clouds=0.9,
        cloud_col=(140, 143, 150),
        rain=0.15,
        wet=True,
        drops=1,
        blur=0.3,
        contrast=0.82,
        saturation=0.8,
        noise=2.5,
        fog=0.1,
        shading=0.03,
        change=0.085,
    ),
    "night": _cond(
        season="summer",
        gain=1.0,
        sky=((2, 3, 8), (6, 7, 12)),
        clouds=0.0,
        headlight=True,
        noise=10.0,
        contrast=1.0,
        saturation=0.7,
        shading=0.0,
        motion=6,
        change=0.3,
    ),
}

#: Presets after the paper's data sets: conditions, frame tolerance and camera step.
#:
#: ``step`` is the camera advance per place as a fraction of the view width: the
#: overlap of neighbouring frames is ``1 - step``. Each traverse is shifted along the
#: route by up to ``offset`` steps, and every frame by a further random ``jitter``
#: steps (standard deviation): frames of different traverses are never sampled at
#: exactly the same spot. Each traverse also sits up to ``zoom`` closer or farther from the scene
#: (a lateral offset, which for a side-looking camera changes the scale and, through
#: the layers' parallax, the overlap of near and far objects). ``tolerance`` follows the paper
#: (RobotCar 2, Nordland 0, SFU-Mountain 1): the urban route advances a quarter view
#: per place, so +-2 frames is half a view; the railway advances half a view per
#: place, so neighbouring frames share only half their content and the traverse
#: offsets (at most 0.2 of a step) stay far below the half-step that would make a
#: neighbour the better match, hence tolerance 0 as in the paper's subsampled
#: Nordland; the forest trail advances a third of a view, tolerance 1.
PRESETS: dict[str, dict] = {
    "urban": {
        "conditions": tuple(_URBAN),
        "tolerance": 2,
        "step": 0.25,
        "offset": 0.15,
        "jitter": 0.2,
        "zoom": 0.03,
        "description": "RobotCar-like city street",
        "params": _URBAN,
    },
    "railway": {
        "conditions": tuple(_RAILWAY),
        "tolerance": 0,
        "step": 0.5,
        "offset": 0.08,
        "jitter": 0.06,
        "zoom": 0.02,
        "description": "Nordland-like railway through four seasons",
        "params": _RAILWAY,
    },
    "forest": {
        "conditions": tuple(_FOREST),
        "tolerance": 1,
        "step": 0.33,
        "offset": 0.12,
        "jitter": 0.15,
        "zoom": 0.03,
        "description": "SFU-Mountain-like forest trail",
        "params": _FOREST,
    },
}

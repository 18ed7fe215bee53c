"""A procedural multi-condition world: routes rendered under many conditions.

The real data sets of the paper (Oxford RobotCar, Nordland, SFU-Mountain) are large and
licensed; this package renders small look-alikes on the fly, in the same folder layout
(:mod:`hopslite.data.datasets`), so every loader and chapter runs on them unchanged.

How a route is made
-------------------
A route is a long side-looking *scene strip* built once per (preset, places, seed):
three layers at different depths (distant skyline or mountains; the street, fields or
forest; near poles, lamp posts, signs and trunks), each moving with its own parallax,
in front of a sky. Every pixel of a layer stores a base colour and a *material* (wall,
window, foliage, conifer, grass, ground, roof, lamp, ...). A condition re-colours the
materials (seasonal foliage, bare trees, snow on every upward-facing edge, wet ground,
lit windows and street lamps), lights them (gain, colour temperature, fog growing with
depth) and then adds per-frame effects (rain streaks and lens drops, blur, contrast,
sensor noise, sun glare, a robot's headlight). Place i is a camera window at
``x = i * step``: consecutive places overlap by ``1 - step / width`` of the view, so
neighbouring frames look alike and the frame tolerance matters. Each condition is one
*traverse*, with its own lateral offset, scale, roll and small per-frame jitter, and its
own transient objects (cars, pedestrians, walkers) drawn into the street layer.

Two per-condition settings make traverses differ beyond their light and season, as
real revisits do: ``change``, the fraction of the scene's objects (trees, buildings,
signs, rocks; never the terrain) that this traverse does not see, drawn independently
per traverse (vegetation cut or grown, things moved, built or torn down; the same
object is missing from two traverses only by chance), and a deterministic camera pose
(``pose_scale``, ``pose_dy``, ``pose_roll``, ``pose_shift``: another lane, a re-mounted
camera). Their values, with each preset's lighting, were fitted so that the default
extractor's single-reference Recall@1 matrix matches the paper's NetVLAD matrix of the
data set the preset stands for (``benchmarks/calibrate_world.py``); multi-reference
results played no part in the fit.

Rendering 1,000 places x 6 conditions of the urban preset took 36-39 s here (2 cores,
shared with other work; two threads, one per condition at a time); a render is about 55 MB of
160x120 JPEGs.

Everything is a pure function of the arguments (seeds are arguments, never global
state); renders are cached on disk under a content key that includes
:data:`GENERATOR_VERSION`.

The package's modules:

- :mod:`~hopslite.data.world.presets`: the calibrated settings (:data:`PRESETS`);
- :mod:`~hopslite.data.world.canvas`: image size, materials and the painting layers;
- :mod:`~hopslite.data.world.urban` and :mod:`~hopslite.data.world.landscapes`: the
  urban, railway and forest scene generators;
- :mod:`~hopslite.data.world.scenes`: a route's scene, built once, and a traverse's
  transient objects;
- :mod:`~hopslite.data.world.traverse`: a condition's colours and light, and the camera
  views of one traverse with their per-frame effects;
- :mod:`~hopslite.data.world.render`: :func:`render_world`, which writes and caches a
  route;
- :mod:`~hopslite.data.world.landmarks`: :func:`render_landmarks` and
  :func:`landmark_views`.

Everything public is imported here (``from hopslite.data.world import render_world``);
the modules share their private helpers with one another and with nothing else.
"""

from .canvas import IMAGE_SIZE
from .landmarks import LANDMARK_VERSION, landmark_views, render_landmarks
from .presets import PRESETS
from .render import GENERATOR_VERSION, render_world

__all__ = [
    "PRESETS",
    "GENERATOR_VERSION",
    "IMAGE_SIZE",
    "LANDMARK_VERSION",
    "render_world",
    "render_landmarks",
    "landmark_views",
]

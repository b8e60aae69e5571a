"""Where the robot comes to rest lying on a side, from its collision geometry (robot.yaml): the
attitude the self-righting machine levels on before a flip, instead of the accelerometer, whose
bias (20 mg: ~1 deg) would become a roll and pitch error at the catch. Plain logic, no middleware.

Lying on flat ground on both wheels, the body rotates only about body y (the two canted wheels are
mirror images, so the axle midline is level), resting on the wheels and one end. In that plane
the CoM height above the ground, H(b) = com . u(b) - (lowest point along u(b)), with u(b) the world
up direction in base_link, has its local minima at the rest attitudes.
Shapes, as the simulator builds them (leap_sim.urdf): the body box, the two wheel cylinders and
the foot sphere (leg retracted)."""
import math

import numpy as np


def lowest_points(params, ups):
    """Lowest height along each row of ``ups`` (unit world-up directions in base_link, N x 3)
    over the robot's collision shapes, leg retracted."""
    ups = np.atleast_2d(np.asarray(ups, float))
    half = 0.5 * np.asarray(params.get("body.size"), float)
    heights = [ups @ params.body_box_center() - np.abs(ups * half).sum(axis=1)]
    r, w = params.get("wheel.radius"), params.get("wheel.width")
    for c, a in zip(params.wheel_centers(), params.wheel_axes()):
        along = ups @ a
        across = np.linalg.norm(ups - np.outer(along, a), axis=1)
        heights.append(ups @ c - r * across - 0.5 * w * np.abs(along))
    rf = params.get("leg.foot_radius")
    heights.append(ups @ (params.foot_point(0.0) + np.array([0.0, 0.0, rf])) - rf)
    return np.min(np.stack(heights), axis=0)


def rest_up_directions(params, side, step_deg=0.02):
    """World-up directions in base_link (unit, y = 0) at which the robot lying on ``side`` (+1:
    body x up, -1: body x down) rests, lowest CoM first."""
    _, com, _ = params.mass_properties(0.0)
    angles = np.radians(np.arange(-80.0, 80.0 + step_deg, step_deg))
    ups = np.stack([side * np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    height = ups @ com - lowest_points(params, ups)
    inner = np.arange(1, len(angles) - 1)
    minima = inner[(height[inner] < height[inner - 1]) & (height[inner] <= height[inner + 1])]
    return [ups[k] for k in sorted(minima, key=lambda k: height[k])]


def nearest_rest(rests, measured_up, within_deg):
    """The rest direction within ``within_deg`` of ``measured_up`` (unit or not), or None."""
    f = np.asarray(measured_up, float)
    norm = float(np.linalg.norm(f))
    if not rests or norm < 1e-6 or not math.isfinite(norm):
        return None
    best = max(rests, key=lambda u: float(u @ f))
    return best if float(best @ f) / norm >= math.cos(math.radians(within_deg)) else None

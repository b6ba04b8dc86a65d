"""Figure 9: an episode rendered with each agent's id and decision priority drawn on it.

Frames come from the env's ``rgb_array`` rendering (highway-env's pygame viewer, headless); each
controlled vehicle gets a label ``AV<i> H`` (high priority: urgency above the threshold, it keeps
its own best action) or ``AV<i> L`` (low priority: it proposes its top-n actions to the global
Q) with its urgency. Written with Pillow: an animated GIF, and a PNG strip of three consecutive
frames (the paper's t-2, t-1, t). MP4 needs ``imageio`` with ``imageio-ffmpeg`` (not a dependency).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

RENDER_CONFIG = {"screen_width": 1400, "screen_height": 170, "scaling": 3.0, "centering_position": [0.3, 0.5]}
"""Viewer settings that fit six lanes and a few hundred metres of road."""


OUTPUT_SUFFIXES = (".gif", ".mp4")


def check_output(path: str | Path) -> Path:
    """``path`` if this module can write a video there (``.gif``; ``.mp4`` with imageio), checked
    before an episode is played: ``ValueError`` naming the path and what would fit."""
    path = Path(path)
    if path.suffix.lower() not in OUTPUT_SUFFIXES:
        raise ValueError(f"--out {str(path)!r}: the video must be a {' or '.join(OUTPUT_SUFFIXES)} file")
    if path.suffix.lower() == ".mp4":
        import importlib.util

        if importlib.util.find_spec("imageio") is None:
            raise ValueError(f"--out {str(path)!r}: MP4 output needs `pip install imageio imageio-ffmpeg`; use a .gif")
    return path


def headless() -> None:
    """Render offscreen the way highway-env documents it (``offscreen_rendering`` and SDL's dummy
    drivers) where no display is set, so pygame neither opens a window nor prints SDL's
    ``XDG_RUNTIME_DIR is invalid`` on every recording."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("SDL_AUDIODRIVER", "dummy")


def _font(size: int = 13):
    from PIL import ImageFont

    for name in ("DejaVuSans-Bold.ttf", "DejaVuSans.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default()


def annotate(frame: np.ndarray, labels: list[tuple[tuple[int, int], str, bool]], caption: str = "") -> np.ndarray:
    """Draw ``(pixel position, text, high priority)`` labels and a caption on an RGB frame."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(np.ascontiguousarray(frame))
    draw = ImageDraw.Draw(image)
    font = _font(13)
    for (px, py), text, high in labels:
        color = (200, 30, 30) if high else (20, 90, 200)
        x, y = int(px) - 14, int(py) - 26
        box = draw.textbbox((x, y), text, font=font)
        draw.rectangle((box[0] - 2, box[1] - 1, box[2] + 2, box[3] + 1), fill=(255, 255, 255), outline=color)
        draw.text((x, y), text, fill=color, font=font)
    if caption:
        draw.text((6, image.height - 20), caption, fill=(0, 0, 0), font=_font(14))
    return np.asarray(image)


def record_episode(
    policy: Any,
    scenario: str = "normal",
    seed: int = 0,
    config: dict | None = None,
    urgency_threshold: float = 1.0,
    urgency_config: Any = None,
    max_steps: int | None = None,
) -> tuple[list[np.ndarray], dict[str, Any]]:
    """Play one episode with ``policy`` (a model or a callable), rendering an annotated frame per step.

    :return: the frames and a summary (length, crashed, per-step urgencies)
    """
    import gymnasium as gym

    from sb3_mqlc.common.urgency import UrgencyConfig, urgency
    from sb3_mqlc.envs import register_envs
    from sb3_mqlc.experiments.metrics import as_policy

    register_envs()
    headless()
    env = gym.make(
        "MultiAgentHighway-v0",
        scenario=scenario,
        config={**RENDER_CONFIG, "offscreen_rendering": True, **(config or {})},
        render_mode="rgb_array",
    )
    sim: Any = env.unwrapped  # the highway env: config, viewer, controlled_vehicles
    lanes = sim.config["lanes_count"]
    urgency_config = urgency_config or UrgencyConfig(lanes_count=lanes)
    act = as_policy(policy)
    obs, _ = env.reset(seed=int(seed))
    frames, urgencies, done, t, crashed = [], [], False, 0, False
    while True:
        values = np.asarray(urgency(np.asarray(obs, dtype=np.float32), urgency_config), dtype=np.float64)
        urgencies.append(values.tolist())
        frame = np.asarray(env.render())
        surface = sim.viewer.sim_surface
        labels = []
        for i, vehicle in enumerate(sim.controlled_vehicles):
            high = bool(values[i] > urgency_threshold)
            text = f"AV{i + 1} {'H' if high else 'L'} {values[i]:.2f}"
            labels.append((surface.vec2pix(vehicle.position), text, high))
        caption = f"t = {t} s   H: high priority (urgency > {urgency_threshold:g}), L: low priority"
        if crashed:
            caption += "   CRASH"
        frames.append(annotate(frame, labels, caption))
        if done or (max_steps is not None and t >= max_steps):
            break
        obs, _, terminated, truncated, info = env.step(act(obs))
        crashed = bool(np.any(info["crashed"]))
        done = terminated or truncated
        t += 1
    env.close()
    return frames, {"length": t, "crashed": crashed, "urgency": urgencies}


def save_gif(frames: list[np.ndarray], path: str | Path, fps: float = 2.0) -> Path:
    """An animated GIF (Pillow); ``.mp4`` paths go through imageio if it is installed."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".mp4":
        try:
            import imageio.v2 as imageio
        except ImportError as exc:  # pragma: no cover - optional dependency
            raise ImportError("MP4 output needs `pip install imageio imageio-ffmpeg`; use a .gif path") from exc
        imageio.mimsave(path, list(frames), fps=fps)
        return path
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return path


def save_strip(frames: list[np.ndarray], path: str | Path, end: int | None = None, count: int = 3) -> Path:
    """``count`` consecutive frames ending at ``end`` (default: the last), stacked vertically, as PNG."""
    from PIL import Image

    end = len(frames) if end is None else min(max(end, count), len(frames))
    chosen = frames[max(end - count, 0) : end]
    strip = np.concatenate(chosen, axis=0)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(strip).save(path)
    return path

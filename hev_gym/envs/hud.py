"""The head-up display drawn over HEVLap-v0's ``rgb_array`` frames (Pillow; no display).

A panel along the bottom shows the speed and gear, a bar per power path — the engine's
shaft power (0 to its maximum) and the motor's (motoring to the right, regenerating to the
left of zero, to its maximum either way) — the split u on its [-1, 1] scale and the
battery's SOC; the top left shows the lap clock (lap k of n, the time) and the distance.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

ENGINE_COLOUR = (240, 140, 30)
MOTOR_COLOUR = (60, 150, 245)
REGEN_COLOUR = (70, 205, 110)
TEXT = (245, 245, 245)
DIM = (170, 170, 170)


@dataclass(frozen=True)
class HudValues:
    """What the HUD shows, in the units it shows them."""

    speed_kmh: float
    gear: int
    soc: float
    engine_kW: float
    motor_kW: float
    engine_max_kW: float
    motor_max_kW: float
    split: float
    t_s: float
    lap: int
    laps: int
    distance_m: float


@lru_cache(maxsize=16)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=max(6, int(size)))


def _clock(t_s: float) -> str:
    m, s = divmod(max(t_s, 0.0), 60.0)
    return f"{int(m)}:{s:04.1f}"


def draw_hud(frame: np.ndarray, v: HudValues) -> np.ndarray:
    """Return a copy of the (H, W, 3) uint8 ``frame`` with the HUD drawn over it."""
    h, w = frame.shape[:2]
    img = Image.fromarray(np.ascontiguousarray(frame[..., :3], dtype=np.uint8)).convert("RGBA")
    layer = Image.new("RGBA", img.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(layer)
    u = h / 360.0  # the layout's unit: sizes scale with the frame
    pad = max(2, int(6 * u))
    panel_h = int(78 * u)
    top = h - panel_h
    d.rectangle((0, top, w, h), fill=(10, 12, 16, 170))
    big, mid, small = _font(int(34 * u)), _font(int(15 * u)), _font(int(12 * u))

    # speed and gear
    d.text((pad, top + pad), f"{v.speed_kmh:3.0f}", font=big, fill=TEXT)
    d.text((pad, top + int(44 * u)), "km/h", font=small, fill=DIM)
    d.text((pad + int(62 * u), top + int(44 * u)), f"gear {v.gear}", font=small, fill=DIM)

    # power bars
    x0 = int(0.25 * w)
    bar_w = int(0.45 * w)
    bar_h = max(3, int(11 * u))
    label_w = int(58 * u)
    bx0, bx1 = x0 + label_w, x0 + label_w + bar_w - label_w
    for row, (name, kw, kw_max, signed) in enumerate(
        (("engine", v.engine_kW, v.engine_max_kW, False), ("motor", v.motor_kW, v.motor_max_kW, True))
    ):
        y = top + pad + row * int(24 * u)
        d.text((x0, y - int(2 * u)), name, font=mid, fill=TEXT)
        d.rectangle((bx0, y, bx1, y + bar_h), fill=(60, 60, 66, 220))
        frac = 0.0 if kw_max <= 0 else max(-1.0, min(1.0, kw / kw_max))
        if signed:
            zero = (bx0 + bx1) // 2
            end = int(zero + frac * (bx1 - zero))
            colour = MOTOR_COLOUR if frac >= 0 else REGEN_COLOUR
            d.rectangle((min(zero, end), y, max(zero, end), y + bar_h), fill=colour + (255,))
            d.line((zero, y - 2, zero, y + bar_h + 2), fill=TEXT + (255,), width=1)
        else:
            end = int(bx0 + max(frac, 0.0) * (bx1 - bx0))
            d.rectangle((bx0, y, end, y + bar_h), fill=ENGINE_COLOUR + (255,))
        d.text((bx1 + pad, y - int(2 * u)), f"{kw:+5.0f} kW", font=small, fill=TEXT)

    # the split u on [-1, 1]
    y = top + pad + 2 * int(24 * u)
    d.text((x0, y - int(2 * u)), "split u", font=mid, fill=TEXT)
    d.line((bx0, y + bar_h // 2, bx1, y + bar_h // 2), fill=DIM + (255,), width=max(1, int(2 * u)))
    for tick in (-1.0, 0.0, 1.0):
        tx = int(bx0 + (tick + 1.0) / 2.0 * (bx1 - bx0))
        d.line((tx, y, tx, y + bar_h), fill=DIM + (255,), width=1)
    ux = int(bx0 + (max(-1.0, min(1.0, v.split)) + 1.0) / 2.0 * (bx1 - bx0))
    r = max(2, bar_h // 2 + 1)
    d.ellipse((ux - r, y + bar_h // 2 - r, ux + r, y + bar_h // 2 + r), fill=(255, 230, 60, 255))
    d.text((bx1 + pad + r, y - int(2 * u)), f"{v.split:+.2f}", font=small, fill=TEXT)

    # SOC gauge
    gx0 = int(0.86 * w)
    gx1 = w - pad
    gy0, gy1 = top + pad + int(4 * u), h - pad - int(16 * u)
    d.rectangle((gx0, gy0, gx1, gy1), outline=TEXT + (255,), width=max(1, int(u)))
    soc = max(0.0, min(1.0, v.soc))
    fill_top = int(gy1 - soc * (gy1 - gy0))
    colour = REGEN_COLOUR if soc > 0.3 else (230, 70, 50)
    d.rectangle((gx0 + 2, fill_top, gx1 - 2, gy1 - 2), fill=colour + (255,))
    d.text((gx0, gy1 + int(2 * u)), f"SOC {100 * v.soc:4.1f}%", font=small, fill=TEXT)

    # lap clock, top left
    clock = f"lap {min(v.lap, v.laps)}/{v.laps}  {_clock(v.t_s)}"
    cw = int(d.textlength(clock, font=mid)) + 2 * pad
    d.rectangle((0, 0, cw, int(40 * u)), fill=(10, 12, 16, 170))
    d.text((pad, int(3 * u)), clock, font=mid, fill=TEXT)
    d.text((pad, int(21 * u)), f"{v.distance_m:7.0f} m", font=small, fill=DIM)
    out = Image.alpha_composite(img, layer).convert("RGB")
    return np.asarray(out, dtype=np.uint8).copy()

"""Top-view drawing of the cliff plane for ``render_mode`` ``"rgb_array"`` and ``"human"``.

The picture is the unrolled cliff plane seen from above (docs/design.md, Frame): ``y`` (across)
runs to the right of the screen and ``x`` (down the slope) runs down the screen, so the plateau
with the anchors is at the top and the cliff edge ``x = 0`` is a horizontal line. One fixed pixel
scale fits the whole workspace (plateau with the anchors, the face down to ``length``, and the
``margin`` on every side), and a panel on the right holds the HUD and the legend.

Drawn, back to front: the plateau and the slope bands of the face (shaded by slope, each labelled
with its angle), a metric grid, the nominal workspace, the edge, unsafe regions (hatched red),
bumps, rocks, the planned path, the rappeller's trail, the tethers (coloured by tension from green
at 0 through yellow to red at ``tether.f_max``, dashed dark red once broken), the anchors, the
waypoints (numbered; reached ones grey, the current one highlighted, each with its tolerance
circle) and the rappeller (a circle of its radius with a tick along the wheel heading).

pygame (pygame-ce) is imported only when a :class:`Renderer` is built, a window is opened only
in ``"human"`` mode, and ``"rgb_array"`` works headless (``SDL_VIDEODRIVER=dummy`` is set when
unset). Drawing reads the simulation and the task and never writes to them; the only state kept
here is the static background (cached per scenario) and the trail of rendered positions.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cliffbot_env.render_style import (
    ANCHOR,
    BROKEN,
    BUMP_BASE,
    BUMP_TOP,
    EDGE,
    GRID,
    PANEL,
    PANEL_DIM,
    PANEL_TEXT,
    PANEL_W,
    PATH,
    PLATEAU,
    RAPPELLER,
    RAPPELLER_LINE,
    ROCK,
    ROCK_LINE,
    TRAIL,
    TRAIL_MAX,
    UNSAFE,
    WP_CURRENT,
    WP_FUTURE,
    WP_REACHED,
    Color,
    Px,
    fmt_deg,
    fmt_m,
    nice_step,
    slope_color,
    tension_color,
)

if TYPE_CHECKING:
    from cliffbot_env.scenario import Scenario
    from cliffbot_env.sim import Sim
    from cliffbot_env.task import Task


class Renderer:
    """Draws a :class:`~cliffbot_env.sim.Sim` and its :class:`~cliffbot_env.task.Task`.

    Args:
        scenario: the scenario that fixes the view (the env's base scenario: its randomisation
            ranges are included, so every drawn episode fits the same frame size).
        render_mode: ``"rgb_array"`` (frames as ``uint8`` arrays ``H x W x 3``) or ``"human"``
            (a window, ticked at ``metadata["render_fps"]``).
        metadata: the env's metadata (``render_fps`` is read).
        max_map_size: the largest size (px, width x height) of the map area; the panel adds
            :data:`PANEL_W` px on the right. Frame sides are rounded up to multiples of 16.
    """

    def __init__(
        self,
        scenario: Scenario,
        render_mode: str,
        metadata: Mapping[str, Any] | None = None,
        *,
        max_map_size: tuple[int, int] = (440, 720),
    ) -> None:
        if render_mode not in ("rgb_array", "human"):
            raise ValueError(f"render_mode={render_mode!r} is not 'rgb_array' or 'human'")
        if render_mode == "rgb_array":
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        import pygame

        self._pg = pygame
        self.render_mode = render_mode
        self.fps = int((metadata or {}).get("render_fps", 10)) or 10
        self._fit(scenario, max_map_size)
        self._fonts: dict[int, Any] | None = {}
        try:
            pygame.font.init()
            for size in (14, 16, 18, 24):
                self._fonts[size] = pygame.font.Font(None, size)
        except Exception:  # no font support: draw without text
            self._fonts = None
        self._frame = pygame.Surface(self.size)
        self._background: Any = None
        self._background_for: Scenario | None = None
        self._trail: list[Px] = []
        self._trail_sim: Sim | None = None
        self._window: Any = None
        self._clock: Any = None
        self._user_closed = False

    # ------------------------------------------------------------------ geometry
    def _fit(self, s: Scenario, max_map_size: tuple[int, int]) -> None:
        """Choose the view (metres) and the one pixel scale that fits it."""
        r = s.randomize
        width = max(s.width, r.width[1]) if r is not None and r.width is not None else s.width
        top = min(s.anchor_x, 0.0) - (s.margin + 0.05 * s.length)
        self.x_min, self.x_max = top, s.length + s.margin
        self.y_min, self.y_max = -s.margin, width + s.margin
        max_w, max_h = max_map_size
        self.scale = min(max_w / (self.y_max - self.y_min), max_h / (self.x_max - self.x_min))
        map_w = math.ceil((self.y_max - self.y_min) * self.scale)
        map_h = math.ceil((self.x_max - self.x_min) * self.scale)
        w16 = -(-(map_w + PANEL_W) // 16) * 16
        h16 = -(-max(map_h, 480) // 16) * 16
        self.map_w, self.map_h = map_w, h16
        self.size = (w16, h16)

    def to_px(self, x: float, y: float) -> Px:
        """Screen pixel of the plane point ``(x, y)`` (m)."""
        return ((y - self.y_min) * self.scale, (x - self.x_min) * self.scale)

    def _px_poly(self, points: Sequence[Sequence[float]]) -> list[Px]:
        return [self.to_px(p[0], p[1]) for p in points]

    # ------------------------------------------------------------------ text
    def _text(
        self, surf: Any, text: str, pos: Px, size: int = 16, color: Color = (0, 0, 0),
        anchor: str = "topleft",
    ) -> None:  # fmt: skip
        if not self._fonts:
            return
        img = self._fonts[size].render(text, True, color)
        rect = img.get_rect(**{anchor: (round(pos[0]), round(pos[1]))})
        surf.blit(img, rect)

    def _dashed(
        self, surf: Any, color: Color, points: Sequence[Px], width: int = 1,
        dash: float = 8.0, gap: float = 6.0,
    ) -> None:  # fmt: skip
        """A dashed polyline; the pattern runs on across corners."""
        draw = self._pg.draw.line
        on, left = True, dash
        for (x0, y0), (x1, y1) in zip(points, points[1:]):
            seg = math.hypot(x1 - x0, y1 - y0)
            pos = 0.0
            while seg > 0 and pos < seg:
                step = min(left, seg - pos)
                if on:
                    t0, t1 = pos / seg, (pos + step) / seg
                    a = (x0 + (x1 - x0) * t0, y0 + (y1 - y0) * t0)
                    b = (x0 + (x1 - x0) * t1, y0 + (y1 - y0) * t1)
                    draw(surf, color, a, b, width)
                pos += step
                left -= step
                if left <= 1e-9:
                    on = not on
                    left = dash if on else gap

    # ------------------------------------------------------------------ background
    def _build_background(self, s: Scenario) -> Any:
        """Every static layer of scenario ``s``: terrain, grid, obstacles, path, legend."""
        pg = self._pg
        bg = pg.Surface(self.size)
        w, h = self.map_w, self.map_h
        scale = self.scale
        _, y_edge = self.to_px(0.0, 0.0)
        # plateau and slope bands
        bg.fill(PLATEAU, pg.Rect(0, 0, w, math.ceil(y_edge)))
        bands = list(s.slope)
        for j, (x0, deg) in enumerate(bands):
            x1 = bands[j + 1][0] if j + 1 < len(bands) else None
            top = self.to_px(x0, 0.0)[1]
            bottom = self.to_px(x1, 0.0)[1] if x1 is not None else h
            if bottom <= 0 or top >= h:
                continue
            bg.fill(slope_color(deg), pg.Rect(0, round(top), w, math.ceil(bottom - top) + 1))
        # grid (translucent), labelled along the left and top sides
        grid = pg.Surface((w, h), pg.SRCALPHA)
        step = nice_step(scale)
        k0 = math.ceil(self.x_min / step)
        xs = [k * step for k in range(k0, int(self.x_max / step) + 1)]
        ys = [k * step for k in range(math.ceil(self.y_min / step), int(self.y_max / step) + 1)]
        for gx in xs:
            py = self.to_px(gx, 0.0)[1]
            pg.draw.line(grid, (*GRID, 28), (0, py), (w, py))
        for gy in ys:
            px = self.to_px(0.0, gy)[0]
            pg.draw.line(grid, (*GRID, 28), (px, 0), (px, h))
        bg.blit(grid, (0, 0))
        for gx in xs:
            if abs(gx) > 1e-9:
                self._text(bg, fmt_m(round(gx, 6)), (3, self.to_px(gx, 0.0)[1] - 1), 14,
                           (70, 60, 50), "bottomleft")  # fmt: skip
        for gy in ys:
            self._text(bg, f"y {gy:g}", (self.to_px(0.0, gy)[0] + 2, 2), 14, (70, 80, 60))
        # nominal workspace
        ws = [(0.0, 0.0), (0.0, s.width), (s.length, s.width), (s.length, 0.0), (0.0, 0.0)]
        self._dashed(bg, (90, 80, 70), self._px_poly(ws), 1, 5.0, 5.0)
        # slope labels (right side of each band, below the anchors) and the edge
        for j, (x0, deg) in enumerate(bands):
            top = self.to_px(x0, 0.0)[1]
            dark = deg > 50.0
            self._text(bg, f"\u03b1 = {fmt_deg(deg)}", (w - 5, top + 14), 18,
                       (250, 244, 230) if dark else (60, 44, 34), "topright")  # fmt: skip
            if j > 0:
                self._dashed(bg, EDGE, [(0, top), (w, top)], 2, 10.0, 6.0)
        pg.draw.line(bg, EDGE, (0, y_edge), (w, y_edge), 3)
        mid = self.to_px(0.0, s.width / 2)[0]
        self._text(bg, "cliff edge  x = 0", (mid, y_edge - 3), 14, EDGE, "midbottom")
        if y_edge > 48:
            self._text(bg, "plateau", (mid, y_edge / 2 + 4), 16, (70, 80, 60), "center")
        # unsafe regions, bumps, rocks
        for region in s.unsafe:
            self._draw_unsafe(bg, self._px_poly(region.vertices))
        for bump in s.bumps:
            self._draw_bump(bg, bump)
        for rock in s.rocks:
            poly = self._px_poly(rock.vertices)
            pg.draw.polygon(bg, ROCK, poly)
            pg.draw.polygon(bg, ROCK_LINE, poly, 2)
        # planned path, start marker
        path = self._px_poly([s.start, *s.waypoints])
        if len(path) > 1:
            self._dashed(bg, PATH, path, 2, 7.0, 4.0)
        sx, sy = self.to_px(*s.start)
        pg.draw.rect(bg, PATH, pg.Rect(round(sx) - 4, round(sy) - 4, 9, 9), 1)
        gap = max(8.0, s.rappeller.radius * self.scale + 4.0)  # clear of the rappeller
        self._text(bg, "start", (sx - gap, sy), 14, PATH, "midright")
        # clip everything to the map; the panel with its static legend
        bg.fill(PANEL, pg.Rect(w, 0, self.size[0] - w, h))
        pg.draw.line(bg, (20, 22, 28), (w, 0), (w, h), 2)
        self._draw_legend(bg, s)
        return bg

    def _draw_unsafe(self, surf: Any, poly: list[Px]) -> None:
        pg = self._pg
        xs, ys = [p[0] for p in poly], [p[1] for p in poly]
        x0, y0 = math.floor(min(xs)), math.floor(min(ys))
        bw, bh = math.ceil(max(xs)) - x0 + 1, math.ceil(max(ys)) - y0 + 1
        local = [(x - x0, y - y0) for x, y in poly]
        layer = pg.Surface((bw, bh), pg.SRCALPHA)
        layer.fill((*UNSAFE, 60))
        for c in range(-bh, bw, 9):  # hatch at 45 deg
            pg.draw.line(layer, (*UNSAFE, 200), (c, bh), (c + bh, 0), 2)
        mask = pg.Surface((bw, bh), pg.SRCALPHA)
        mask.fill((0, 0, 0, 0))
        pg.draw.polygon(mask, (255, 255, 255, 255), local)
        layer.blit(mask, (0, 0), special_flags=pg.BLEND_RGBA_MULT)
        surf.blit(layer, (x0, y0))
        pg.draw.polygon(surf, UNSAFE, poly, 2)

    def _draw_bump(self, surf: Any, bump: Any) -> None:
        """A bump as its base footprint with the flat top darker, along the ridge direction."""
        pg = self._pg
        cx, cy = bump.center
        a = math.radians(bump.angle_deg)
        ux, uy = math.cos(a), math.sin(a)  # along the ridge
        nx, ny = -uy, ux  # across it
        half_base = bump.top / 2 + bump.height / math.tan(math.radians(bump.face_deg))
        for half_w, color in ((half_base, BUMP_BASE), (max(bump.top / 2, 0.004), BUMP_TOP)):
            hl = bump.length / 2
            corners = [
                (cx + sx * hl * ux + sw * half_w * nx, cy + sx * hl * uy + sw * half_w * ny)
                for sx, sw in ((-1, -1), (1, -1), (1, 1), (-1, 1))
            ]
            pg.draw.polygon(surf, color, self._px_poly(corners))
        hl = bump.length / 2
        corners = [
            (cx + sx * hl * ux + sw * half_base * nx, cy + sx * hl * uy + sw * half_base * ny)
            for sx, sw in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]
        pg.draw.polygon(surf, BUMP_TOP, self._px_poly(corners), 1)

    def _draw_legend(self, surf: Any, s: Scenario) -> None:
        pg = self._pg
        x0 = self.map_w + 14
        y = self.size[1] - 222
        self._text(surf, "legend", (x0, y), 16, PANEL_DIM)
        y += 22
        # tension colour bar
        bar_w = PANEL_W - 40
        for i in range(bar_w):
            c = tension_color(s.tether.f_max * i / (bar_w - 1), s.tether.f_max)
            pg.draw.line(surf, c, (x0 + i, y), (x0 + i, y + 10))
        self._text(surf, "0", (x0, y + 13), 14, PANEL_DIM)
        self._text(surf, f"F_max {s.tether.f_max:g} N", (x0 + bar_w, y + 13), 14, PANEL_DIM,
                   "topright")  # fmt: skip
        self._text(surf, "tether tension", (x0, y + 27), 14, PANEL_DIM)
        y += 50

        def rappeller(cx: int, cy: int) -> None:
            pg.draw.circle(surf, RAPPELLER, (cx, cy), 6)
            pg.draw.line(surf, RAPPELLER_LINE, (cx, cy), (cx, cy + 9), 2)

        def path_and_trail(cx: int, cy: int) -> None:
            self._dashed(surf, PATH, [(cx - 8, cy - 3), (cx + 8, cy - 3)], 2, 5.0, 3.0)
            pg.draw.line(surf, TRAIL, (cx - 8, cy + 3), (cx + 8, cy + 3), 2)

        rows = [
            ("anchor", lambda cx, cy: pg.draw.rect(surf, ANCHOR, pg.Rect(cx - 6, cy - 6, 12, 12))),
            ("rappeller", rappeller),
            ("waypoint (current)", lambda cx, cy: pg.draw.circle(surf, WP_CURRENT, (cx, cy), 5)),
            ("rock", lambda cx, cy: pg.draw.rect(surf, ROCK, pg.Rect(cx - 6, cy - 5, 12, 10))),
            ("unsafe region", lambda cx, cy: pg.draw.rect(surf, UNSAFE, pg.Rect(cx - 6, cy - 5,
                                                                                 12, 10), 2)),
            ("planned path / trail", path_and_trail),
            ("broken tether", lambda cx, cy: self._dashed(
                surf, BROKEN, [(cx - 8, cy), (cx + 8, cy)], 3, 4.0, 3.0)),
        ]  # fmt: skip
        for label, icon in rows:
            icon(x0 + 8, y + 7)
            self._text(surf, label, (x0 + 24, y), 14, PANEL_TEXT)
            y += 19

    # ------------------------------------------------------------------ per frame
    def render(self, sim: Sim, task: Task | None = None) -> np.ndarray | None:
        """Draw one frame: an ``uint8`` array ``H x W x 3`` in ``"rgb_array"`` mode, else None."""
        pg = self._pg
        s = sim.scenario
        if self._background is None or self._background_for is not s:
            self._background = self._build_background(s)
            self._background_for = s
        if self._trail_sim is not sim:
            self._trail, self._trail_sim = [], sim
        pos = self.to_px(*sim.pos)
        if not self._trail or math.dist(self._trail[-1], pos) >= 1.0:
            self._trail.append(pos)
            if len(self._trail) > TRAIL_MAX:
                del self._trail[: TRAIL_MAX // 2]

        frame = self._frame
        frame.blit(self._background, (0, 0))
        frame.set_clip(pg.Rect(0, 0, self.map_w, self.map_h))
        if len(self._trail) > 1:
            pg.draw.lines(frame, TRAIL, False, self._trail, 2)
        self._draw_waypoints(frame, s, task)
        self._draw_tethers(frame, sim)
        for i, (ax, ay) in enumerate(sim.anchor_pos):
            cx, cy = self.to_px(ax, ay)
            rect = pg.Rect(0, 0, 14, 14)
            rect.center = (round(cx), round(cy))
            pg.draw.rect(frame, ANCHOR, rect)
            pg.draw.rect(frame, (230, 230, 240), rect, 1)
            self._text(frame, "LR"[i], (cx, cy - 9), 16, ANCHOR, "midbottom")
        self._draw_rappeller(frame, sim)
        frame.set_clip(None)
        self._draw_hud(frame, sim, task)

        if self.render_mode == "rgb_array":
            return np.ascontiguousarray(pg.surfarray.array3d(frame).transpose(1, 0, 2))
        self._show(frame)
        return None

    def _draw_waypoints(self, surf: Any, s: Scenario, task: Task | None) -> None:
        pg = self._pg
        current = task.index if task is not None else 0
        order = [i for i in range(len(s.waypoints)) if i != current]
        if current < len(s.waypoints):
            order.append(current)  # the current one on top
        tol = max(2, round(s.waypoint_tolerance * self.scale))
        for i in order:
            cx, cy = self.to_px(*s.waypoints[i])
            c = (round(cx), round(cy))
            if i < current:
                color, r = WP_REACHED, 4
            elif i == current:
                color, r = WP_CURRENT, 6
            else:
                color, r = WP_FUTURE, 5
            pg.draw.circle(surf, color, c, tol, 1)
            if i == current:
                pg.draw.circle(surf, color, c, max(tol + 5, 11), 2)
            pg.draw.circle(surf, color, c, r)
            pg.draw.circle(surf, (20, 20, 24), c, r, 1)
            self._text(surf, str(i + 1), (cx + 10, cy - 6), 18, (20, 20, 24), "bottomleft")
            self._text(surf, str(i + 1), (cx + 9, cy - 7), 18, color, "bottomleft")

    def _draw_tethers(self, surf: Any, sim: Sim) -> None:
        pg = self._pg
        f_max = sim.scenario.tether.f_max
        for i in (0, 1):
            pts = [self.to_px(x, y) for x, y in sim.tether_points(i)]
            if len(pts) < 2:
                continue
            if sim.broken[i]:
                self._dashed(surf, BROKEN, pts, 3, 7.0, 5.0)
            else:
                pg.draw.lines(surf, tension_color(sim.tension[i], f_max), False, pts, 3)
                for corner in pts[1:-1]:  # where the tether wraps a rock
                    pg.draw.circle(surf, (255, 255, 255), corner, 3)

    def _draw_rappeller(self, surf: Any, sim: Sim) -> None:
        pg = self._pg
        cx, cy = self.to_px(*sim.pos)
        r = max(4.0, sim.scenario.rappeller.radius * self.scale)
        c = (round(cx), round(cy))
        pg.draw.circle(surf, RAPPELLER, c, round(r))
        pg.draw.circle(surf, RAPPELLER_LINE, c, round(r), 2)
        # heading tick: steer 0 is down the slope (+x, down the screen)
        dx, dy = math.sin(sim.steer), math.cos(sim.steer)
        tip = (cx + dx * (r + 5), cy + dy * (r + 5))
        pg.draw.line(surf, RAPPELLER_LINE, c, tip, 3)
        pg.draw.circle(surf, RAPPELLER_LINE, c, 2)

    def _draw_hud(self, surf: Any, sim: Sim, task: Task | None) -> None:
        if not self._fonts:
            return
        s = sim.scenario
        x0 = self.map_w + 14
        y = 12
        self._text(surf, s.name, (x0, y), 24, PANEL_TEXT)
        y += 30
        n = len(s.waypoints)
        lines: list[tuple[str, Color]] = [(f"t = {sim.time:.1f} s", PANEL_TEXT)]
        if task is not None:
            shown = n if task.done else task.index + 1
            lines.append((f"waypoint {shown} / {n}", PANEL_TEXT))
        else:
            lines.append((f"waypoints {n}", PANEL_TEXT))
        px, py = sim.pos
        alpha = math.degrees(math.asin(min(1.0, sim.slope_at(px)[0])))
        speed = math.hypot(*sim.vel)
        lines += [
            (f"x {px:.2f} m, y {py:.2f} m", PANEL_TEXT),
            (f"speed {100 * speed:.1f} cm/s", PANEL_TEXT),
            (f"slope here {alpha:.0f}\u00b0", PANEL_TEXT),
        ]
        for text, color in lines:
            self._text(surf, text, (x0, y), 18, color)
            y += 22
        y += 6
        f_max = s.tether.f_max
        for i, side in enumerate("LR"):
            if sim.broken[i]:
                text, color = f"T_{side}  broken", (235, 90, 80)
            else:
                text, color = f"T_{side} {sim.tension[i]:7.1f} N", PANEL_TEXT
            swatch = BROKEN if sim.broken[i] else tension_color(sim.tension[i], f_max)
            self._pg.draw.rect(surf, swatch, self._pg.Rect(x0, y + 3, 10, 10))
            self._text(surf, text, (x0 + 16, y), 18, color)
            y += 22
        peak = getattr(task, "peak_ratio", None)
        if peak is not None:
            self._text(surf, f"peak {100 * peak:.0f}% of F_max", (x0, y), 16, PANEL_DIM)
            y += 20
        y += 8
        if task is not None:
            failure = getattr(task, "failure", None)
            if failure:
                status, color = f"FAILED: {failure}", (240, 100, 90)
            elif task.done:
                status, color = "all waypoints reached", (120, 220, 130)
            else:
                status, color = "", PANEL_TEXT
            if status:
                self._text(surf, status, (x0, y), 16, color)

    # ------------------------------------------------------------------ window
    def _show(self, frame: Any) -> None:
        pg = self._pg
        if self._user_closed:
            return
        if self._window is None:
            pg.display.init()
            self._window = pg.display.set_mode(self.size)
            pg.display.set_caption("cliffbot")
            self._clock = pg.time.Clock()
        for event in pg.event.get():
            if event.type == pg.QUIT:  # the user closed the window: stop showing frames
                self._user_closed = True
                self.close()
                return
        self._window.blit(frame, (0, 0))
        pg.display.flip()
        self._clock.tick(self.fps)

    def close(self) -> None:
        """Close the window, if any (safe to call more than once)."""
        if self._window is not None:
            self._pg.display.quit()
            self._window = None
            self._clock = None

"""Pixel-box arithmetic. Boxes are ``(x0, y0, x1, y1)`` integers with ``x1``/``y1`` exclusive (area and IoU
take a decoder's float boxes too)."""

from __future__ import annotations

from ogamus.core.types import Box


def box_area(box: tuple[float, float, float, float]) -> float:
    x0, y0, x1, y1 = box
    return max(0, x1 - x0) * max(0, y1 - y0)


def box_iou(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> float:
    """Intersection over union; 0 when both boxes are empty. Pixel boxes, or a decoder's float boxes."""
    ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = box_area(a) + box_area(b) - inter
    return inter / union if union > 0 else 0.0


def box_inside_image(box: Box, width: int, height: int) -> bool:
    """A non-empty box lying within a ``width`` x ``height`` image."""
    x0, y0, x1, y1 = box
    return 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height

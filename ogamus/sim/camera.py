"""The simulator's camera delivers JPEG, as many real cameras do: the agent perceives the decoded frame.

Recording stores the JPEG bytes themselves (``Observation.rgb_jpeg``), so a recording holds exactly the pixels
the agent saw and a detector that reads pixels replays bit for bit. Decoding here and in
``recorder.codec.decode_jpeg`` must stay the same call (OpenCV's decoder, BGR to RGB), which a test checks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ogamus.core.errors import SceneError


def jpeg_frame(rgb: NDArray[np.uint8], quality: int) -> tuple[NDArray[np.uint8], bytes]:
    """``(decoded RGB, JPEG bytes)`` of one rendered frame."""
    import cv2

    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise SceneError(f"JPEG encoding of a {rgb.shape} frame failed")
    data = buf.tobytes()
    bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise SceneError(f"the JPEG of a {rgb.shape} frame does not decode")
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8), data

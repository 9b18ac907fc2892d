"""Camera frames into the recording on a thread of their own, dropped rather than waited for.

A JPEG of a 320x240 frame takes milliseconds; the executor thread that delivers the frame runs the
flight's lockstep chain, so it only hands the frame over. The worker holds one frame at a time: a
frame that arrives while it is busy is dropped (counted), never queued behind it. The pixels are
read from the message's own buffer and never written (the intra-process path hands the object over).
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import rerun as rr

from .scene import TIMELINE

JPEG_QUALITY = 80
MM = 1000.0  # depth is sent as uint16 millimetres: half the bytes of float32 metres
DEPTH_MAX_MM = 65535


@dataclass(frozen=True)
class Frame:
    path: str
    stamp_ns: int
    width: int
    height: int
    depth: bool  # 32FC1 metres; else rgb8
    data: object  # the message's buffer (bytes, array.array or a numpy array)


def colour_image(frame: Frame) -> rr.EncodedImage | rr.Image:
    pixels = np.frombuffer(frame.data, dtype=np.uint8)[: frame.height * frame.width * 3]  # type: ignore[call-overload]
    return rr.Image(pixels.reshape(frame.height, frame.width, 3)).compress(jpeg_quality=JPEG_QUALITY)


def depth_image(frame: Frame) -> rr.DepthImage:
    metres = np.frombuffer(frame.data, dtype="<f4")[: frame.height * frame.width]  # type: ignore[call-overload]
    metres = metres.reshape(frame.height, frame.width)
    # +inf (nothing within far) and NaN become 0, Rerun's "no depth".
    mm = np.where(np.isfinite(metres), metres * MM, 0.0).clip(0, DEPTH_MAX_MM).astype(np.uint16)
    return rr.DepthImage(mm, meter=MM)


class FrameWorker:
    """Logs offered frames into ``rec`` from its own thread; ``on_first(path)`` when a path's first frame is drawn."""

    def __init__(self, rec: rr.RecordingStream, on_first: Callable[[str], None] | None = None) -> None:
        self._rec = rec
        self._on_first = on_first
        self._seen: set[str] = set()
        # Two: a step's colour and depth frame come together; with one the depth frame that follows
        # a colour frame was always dropped (measured: a camera flight's view had no depth at all).
        self._queue: queue.Queue[Frame | None] = queue.Queue(maxsize=2)
        self.dropped = 0
        self.logged = 0
        self._thread = threading.Thread(target=self._run, name="quadsim-view-frames", daemon=True)
        self._thread.start()

    def offer(self, frame: Frame, *, wait: bool = False) -> None:
        """Hand a frame over; dropped when the worker is still busy with the previous one (unless ``wait``)."""
        try:
            self._queue.put(frame, block=wait)
        except queue.Full:
            self.dropped += 1

    def close(self) -> None:
        """Log what was handed over, then stop the thread."""
        self._queue.put(None)
        self._thread.join()

    def _run(self) -> None:
        while (frame := self._queue.get()) is not None:
            try:
                image = depth_image(frame) if frame.depth else colour_image(frame)
            except ValueError:  # a frame shorter than its size says: nothing to draw
                self.dropped += 1
                continue
            self._rec.set_time(TIMELINE, duration=frame.stamp_ns * 1e-9)
            self._rec.log(frame.path, image)
            self.logged += 1
            if frame.path not in self._seen:
                self._seen.add(frame.path)
                if self._on_first is not None:
                    self._on_first(frame.path)

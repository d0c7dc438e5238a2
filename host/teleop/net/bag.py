"""Recording a remote-robot session as a ROS 2 bag (rosbag2, MCAP storage, by `rosbags`).

What is written is the wire itself: every command the operator sent and every state
message it received, as the CDR bytes that crossed the network, on the topics of their
key expressions with a leading slash (`/cinegen/v1/puma/cmd/pose`, `.../state/joints`,
...; docs/teleop-network.md), each stamped in the bag with the operator's wall clock
when it was sent or received (the messages' own header.stamp is their sender's clock).
A ROS 2 user replays it (`ros2 bag play`) to a robot or reads it with `rosbags` or the
`mcap` tools.

`--record NAME.mcap` writes the bag folder NAME/ (metadata.yaml and NAME.mcap), as
`ros2 bag record -s mcap -o NAME` would. `BagRecorder.tap` is RemoteRobot's `tap`: it only queues (it runs in the 1 kHz loop and
in Zenoh's callbacks); a thread of its own writes.
"""

from __future__ import annotations

import logging
import queue
import threading
from pathlib import Path

from cinegen.errors import CinegenError
from cinegen.teleop.net import wire

log = logging.getLogger(__name__)

_TYPES = {"cmd/pose": wire.POSE, "cmd/joints": wire.JOINTS, "state/joints": wire.JOINTS, "state/tool": wire.POSE,
          "state/wrench": wire.WRENCH, "state/status": wire.STATUS, "state/contact_model": wire.CONTACT_MODEL}


class BagError(CinegenError):
    """A bag that cannot be written where asked."""


def topic_of(key: str) -> str:
    """The ROS 2 topic of a key expression (what zenoh-bridge-ros2dds maps it to)."""
    return "/" + key


class BagRecorder:
    @staticmethod
    def check(path: str | Path) -> Path:
        """The bag's folder for NAME.mcap, or a one-line BagError."""
        path = Path(path)
        if path.suffix != ".mcap":
            raise BagError(f"{path}: a ROS 2 bag is asked for as NAME.mcap")
        # a rosbag2 bag is a folder: NAME/ holds metadata.yaml and NAME.mcap
        folder = path.with_suffix("")
        if folder.exists():
            raise BagError(f"{folder}: exists already; a bag is written into a new folder (remove it or choose another name)")
        if not folder.parent.is_dir():
            raise BagError(f"{folder.parent}: no such folder for the bag")
        return folder

    def __init__(self, path: str | Path, robot: str):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.folder = self.check(path)
        self.path = self.folder / Path(path).name
        keys = wire.Keys(robot)
        self._types = {f"{keys.base}/{k}": t for k, t in _TYPES.items()}
        self._writer = Writer(self.folder, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.open()
        except Exception as exc:  # rosbags: a folder it cannot make
            raise BagError(f"{path}: cannot write the bag: {exc}") from None
        self._connections = {}
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self.written = 0
        self._thread = threading.Thread(target=self._run, name="bag-writer", daemon=True)
        self._thread.start()

    def tap(self, key: str, data: bytes, t_wall: float) -> None:
        self._queue.put((key, bytes(data), int(t_wall * 1e9)))

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            key, data, ns = item
            conn = self._connections.get(key)
            if conn is None:
                msgtype = self._types.get(key)
                if msgtype is None:
                    log.warning("bag: no ROS type for key %s, not recorded", key)
                    continue
                conn = self._connections[key] = self._writer.add_connection(topic_of(key), msgtype,
                                                                            typestore=wire.typestore())
            self._writer.write(conn, ns, data)
            self.written += 1

    def close(self) -> None:
        """Write what is queued and close the bag (idempotent)."""
        if self._thread is None:
            return
        self._queue.put(None)
        self._thread.join()
        self._thread = None
        self._writer.close()

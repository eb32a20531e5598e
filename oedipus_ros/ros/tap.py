"""Publishers whose serialized messages an in-process recorder can take directly.

Every graph node publishes through :class:`TapPublisher` (``GraphMember.create_publisher``). On its
own it is rclpy's Publisher with one addition, :attr:`TapPublisher.send`: rclpy's public
``Publisher.publish`` of CDR bytes (its type check and handle lock cost ~1.5 us per message over
the handle's own ``publish_raw``, 11.1 against 9.6 us measured with the in-process graph's
messages; the handle's methods are rclpy's private binding, so the public call is the one used).
A recorder in the same process (``oedipus-mission``) attaches a tap with :meth:`TapPublisher.attach`:
from then on every message still goes out over DDS unchanged and its bytes are handed to the tap
as well, in the publishing call. A tap joins late, as a DDS reader does: a TRANSIENT_LOCAL
publisher keeps its last ``depth`` messages (what DDS keeps for a late-joining reader of latched
state, the nodes' first syncs for instance), and :meth:`~TapPublisher.attach` hands them over
first. The recorder then drops its own subscription to that topic:
rclpy's delivery of a message to a raw subscription (the DDS reader, the executor's event, the
take) was measured at ~5 us, about 16 % of a whole aft flight's graph time (docs/SPEED.md),
while the tap is one Python call. A recorder in its own process subscribes as before.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, Any

from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import serialize_message

if TYPE_CHECKING:
    from collections.abc import Callable


class TapPublisher(Publisher):
    """rclpy's Publisher, plus :attr:`send` (CDR bytes out) and an optional in-process tap."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._raw = super().publish  # rclpy's Publisher.publish: bytes go out as CDR unchanged
        self._tap: Callable[[bytes], None] | None = None
        #: until a tap is attached, a latched publisher's last ``depth`` messages (CDR), as DDS keeps
        #: them for a late reader; None for a volatile one (a late reader gets nothing of the past)
        self._history: deque[bytes] | None = None
        #: ``send(data)``: publish CDR bytes (as ``publish(data)``), and hand them to the tap if any
        self.send: Callable[[bytes], None] = self._raw
        if self.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            history = self._history = deque(maxlen=max(1, self.qos_profile.depth))
            raw = self._raw

            def send_kept(data: bytes) -> None:
                raw(data)
                history.append(data)

            self.send = send_kept

    @property
    def tapped(self) -> bool:
        return self._tap is not None

    def attach(self, tap: "Callable[[bytes], None]") -> None:
        """Hand every message published from now on to ``tap(cdr_bytes)`` too, after DDS has it.

        A latched publisher first hands over what it keeps for a late reader (its last ``depth``
        messages, oldest first). One tap per publisher (the recorder); callers look :attr:`send`
        up per step, not once.
        """
        if self._tap is not None:
            raise RuntimeError(f"{self.topic_name}: a tap is attached already")
        raw = self._raw
        self._tap = tap
        kept, self._history = self._history or (), None
        for data in kept:
            tap(data)

        def send(data: bytes) -> None:
            raw(data)
            tap(data)

        self.send = send

    def publish(self, msg: Any) -> None:
        tap = self._tap
        if tap is None and self._history is None:
            super().publish(msg)
            return
        if isinstance(msg, bytes):
            data = msg
        elif isinstance(msg, self.msg_type):
            data = serialize_message(msg)  # the bytes DDS carries
        else:  # rclpy's own error
            raise TypeError(f"Expected {self.msg_type}, got {type(msg)}")
        super().publish(data)
        if tap is not None:
            tap(data)
        else:
            self._history.append(data)

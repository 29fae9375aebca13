"""A stand-in for dynamixel_sdk.PortHandler for the tests: records every packet the
SDK writes and, with a simulated bus attached, answers with the servos' status
packets (so the SDK can also act as an independent master for the XH430 simulator)."""
from __future__ import annotations


class CapturePort:
    def __init__(self, bus=None, baud: int = 4_000_000) -> None:
        self.is_using = False
        self.written: list[bytes] = []
        self.bus = bus
        self.baud = baud
        self._rx = bytearray()

    def clearPort(self) -> None:  # noqa: N802 (the SDK's method names)
        self._rx.clear()

    def release(self) -> "CapturePort":
        """The SDK leaves is_using set after a *Tx() that expects an *Rx() next;
        tests that only look at the transmitted bytes release the port themselves."""
        self.is_using = False
        return self

    def writePort(self, packet) -> int:  # noqa: N802
        data = bytes(packet)
        self.written.append(data)
        if self.bus is not None:
            for _start, reply in self.bus.transmit(data, 10e6 / self.baud):
                self._rx += reply
        return len(data)

    def readPort(self, length: int) -> list[int]:  # noqa: N802
        out = bytes(self._rx[:length])
        del self._rx[:length]
        return list(out)

    def getBytesAvailable(self) -> int:  # noqa: N802
        return len(self._rx)

    def setPacketTimeout(self, packet_length) -> None:  # noqa: N802
        pass

    def setPacketTimeoutMillis(self, msec) -> None:  # noqa: N802
        pass

    def isPacketTimeout(self) -> bool:  # noqa: N802
        return True  # every reply is already in the buffer when the SDK looks

    def getBaudRate(self) -> int:  # noqa: N802
        return self.baud

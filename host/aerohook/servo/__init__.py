"""Dynamixel XH430 bring-up from the ground: find servos on any standard baud rate and
give them the IDs and bus rate the firmware uses, through a USB-RS485 adapter (U2D2)
or through the Teensy in pass-through mode (MAVLink SERIAL_CONTROL).

Modules: ``transport`` (the byte pipes), ``client`` (Protocol 2.0 master),
``scan`` (which servo answers where), ``bringup`` (ID / baud set-up with read-back).
Nothing heavy is imported here."""

"""Register-level device simulators: each speaks its chip's real protocol (I2C
register map, Dynamixel Protocol 2.0 on a byte stream, ESC pulses) and is fed with
physical truth."""

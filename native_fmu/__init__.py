"""Native FMI 2.0 co-simulation FMUs of the blocks, their C generated from the Python core."""

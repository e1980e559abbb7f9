"""Native (C) FMUs: their builds, for linux64 and cross-built for win64."""

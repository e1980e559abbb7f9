"""Native C FMI 2.0 co-simulation FMUs of the project's blocks (issue 21).

``runtime.h`` / ``runtime.c``: the shared FMI 2.0 runtime a block's C glue plugs into (the
state machine, argument checks, logging, FMU states); :mod:`native_fmu.variables`: the C
variables header and the native modelDescription.xml from the Python FMU's;
:mod:`native_fmu.traced`: each block's laws, C traced from the Python core
(:mod:`gptc.ccode`); ``blocks/*.c``: each block's glue; :mod:`native_fmu.build_native`:
compiles a block and zips its FMU.
"""

/* fmi3_host.c: a tiny C FMI 3.0 co-simulation host for the FMI 3.0 front library's tests
   (tests/gptc_fmi/test_fmi3_boundary.py): dlopen the FMU's library, instantiate, set the
   structural parameter n (value reference 1) in configuration mode, set the input u (4),
   initialise, step 100 times, read x (3: n values) and y (5), terminate, free; exit 0 if every
   call returned fmi3OK and y is the sum of x.

       fmi3_host LIBRARY RESOURCES TOKEN N */

#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi3Functions.h"

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    (void)env;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, category ? category : "", message);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name)
#define CHECK(call)                                                                            \
    if ((call) != fmi3OK) {                                                                    \
        fprintf(stderr, "%s failed\n", #call);                                                 \
        return 1;                                                                              \
    }

int main(int argc, char **argv)
{
    if (argc != 5)
        return 2;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "%s\n", dlerror());
        return 1;
    }
    LOAD(fmi3InstantiateCoSimulation); LOAD(fmi3EnterConfigurationMode);
    LOAD(fmi3ExitConfigurationMode); LOAD(fmi3SetUInt64); LOAD(fmi3SetFloat64);
    LOAD(fmi3EnterInitializationMode); LOAD(fmi3ExitInitializationMode); LOAD(fmi3DoStep);
    LOAD(fmi3GetFloat64); LOAD(fmi3Terminate); LOAD(fmi3FreeInstance); LOAD(fmi3GetVersion);
    fmi3UInt64 n = strtoull(argv[4], NULL, 10);
    fmi3Instance c = fmi3InstantiateCoSimulation("host", argv[3], argv[2], fmi3False, fmi3False,
                                                 fmi3False, fmi3False, NULL, 0, NULL, logger,
                                                 NULL);
    if (c == NULL)
        return 1;
    const fmi3ValueReference vr_n = 1, vr_u = 4, vr_xy[2] = {3, 5};
    const fmi3Float64 u = 0.5;
    CHECK(fmi3EnterConfigurationMode(c));
    CHECK(fmi3SetUInt64(c, &vr_n, 1, &n, 1));
    CHECK(fmi3ExitConfigurationMode(c));
    CHECK(fmi3SetFloat64(c, &vr_u, 1, &u, 1));
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, 1.0));
    CHECK(fmi3ExitInitializationMode(c));
    double t = 0.0, h = 0.01, values[65];
    fmi3Boolean event, terminate, early;
    fmi3Float64 reached;
    for (int i = 0; i < 100; i++, t = reached)
        CHECK(fmi3DoStep(c, t, h, fmi3False, &event, &terminate, &early, &reached));
    CHECK(fmi3GetFloat64(c, vr_xy, 2, values, (size_t)n + 1));
    double sum = 0.0;
    for (fmi3UInt64 i = 0; i < n; i++)
        sum += values[i];
    printf("%s t=%.6f x1=%.6f y=%.6f\n", fmi3GetVersion(), t, values[0], values[n]);
    CHECK(fmi3Terminate(c));
    fmi3FreeInstance(c);
    return fabs(sum - values[n]) < 1e-9 && fabs(t - 1.0) < 1e-9 ? 0 : 1;
}

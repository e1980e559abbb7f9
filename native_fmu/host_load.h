/* What the C hosts of native_fmu/ (native_host.c, loop_host.c) share: an FMU given as
   "DIR:ID:GUID" and its binary opened as FMI Library, the FMU Compliance Checker and OMSimulator
   open it: binaries/linux64/<ID>.so with dlopen(RTLD_NOW | RTLD_LOCAL), on Windows
   binaries/win64/<ID>.dll with LoadLibraryA (native_fmu/cross.py cross-builds the hosts). */

#ifndef GPTC_HOST_LOAD_H
#define GPTC_HOST_LOAD_H

#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif
#include <stdio.h>
#include <string.h>

/* Split spec "DIR:ID:GUID" in place at its last two colons (DIR may start with a drive
   letter); 0 when one of the three parts is missing. */
static int split_spec(char *spec, const char **dir, const char **id, const char **guid)
{
    char *g = strrchr(spec, ':'), *i = NULL;
    if (g) {
        *g++ = '\0';
        i = strrchr(spec, ':');
    }
    if (!i || i == spec || !i[1] || !*g)
        return 0;
    *i++ = '\0';
    *dir = spec, *id = i, *guid = g;
    return 1;
}

/* Open the binary of the FMU extracted into dir and write its resources URI (size bytes) into
   uri; NULL, with a message on stderr, when it does not load. */
static void *open_binary(const char *dir, const char *id, char *uri, size_t size)
{
    char path[4200];
#ifdef _WIN32
    snprintf(path, sizeof path, "%s\\binaries\\win64\\%s.dll", dir, id);
    snprintf(uri, size, "file:///%s/resources", dir);
    for (char *c = uri; *c; c++)
        if (*c == '\\')
            *c = '/';
    HMODULE lib = LoadLibraryA(path);
    if (!lib)
        fprintf(stderr, "LoadLibraryA %s: error %lu\n", path, (unsigned long)GetLastError());
    return (void *)lib;
#else
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    snprintf(uri, size, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib)
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
    return lib;
#endif
}

/* The function `name` of an opened binary, NULL if there is none. */
static void *binary_symbol(void *lib, const char *name)
{
#ifdef _WIN32
    return (void *)GetProcAddress((HMODULE)lib, name);
#else
    return dlsym(lib, name);
#endif
}

#endif

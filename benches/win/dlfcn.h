/* The part of <dlfcn.h> that benches/harness.c, benches/fmi3_vs_fmi2.c and tests/platforms/fmucheck.c
 * use, over LoadLibraryA/GetProcAddress, so that they build unchanged for Windows with MinGW:
 *   x86_64-w64-mingw32-gcc -O2 -Ibenches/win -o harness.exe benches/harness.c -static
 * (RTLD_* are accepted and ignored: Windows resolves every import at load time and keeps a
 * DLL's symbols to itself unless exported.) */
#ifndef MRDAMPER_WIN_DLFCN_H
#define MRDAMPER_WIN_DLFCN_H
#include <stdio.h>
#include <windows.h>
#define RTLD_NOW 2
#define RTLD_LOCAL 0
static inline void *dlopen(const char *path, int flags) { (void)flags; return (void *)LoadLibraryA(path); }
static inline void *dlsym(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
static inline int dlclose(void *lib) { return FreeLibrary((HMODULE)lib) ? 0 : 1; }
/* LoadLibraryA's reason is a number: print it as dlerror's text. */
static inline char *dlerror(void) {
    static char text[64];
    snprintf(text, sizeof text, "LoadLibraryA failed: Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#endif

/* A stand-in for Windows' bcryptprimitives.dll, for running the FMU's DLL under wine 8 only
 * (never packaged in the FMU). Rust's std on Windows takes its random bytes (the seeds of
 * HashMap's hasher) from ProcessPrng, which Windows 10 and later have in bcryptprimitives.dll and
 * wine 8 does not: without this file next to the test programs, loading MRDamper.dll fails.
 * RtlGenRandom (advapi32's SystemFunction036) gives the same service on every Windows and wine.
 *
 *   x86_64-w64-mingw32-gcc -O2 -shared -o bcryptprimitives.dll bcryptprimitives.c -ladvapi32
 */
#include <windows.h>

BOOLEAN NTAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size) {
    /* RtlGenRandom takes a ULONG (32 bits on Windows): larger requests in pieces */
    while (size > 0) {
        ULONG n = size > 0x40000000u ? 0x40000000u : (ULONG)size;
        if (!SystemFunction036(data, n)) return FALSE;
        data += n;
        size -= n;
    }
    return TRUE;
}

/* A stand-in for Windows' bcryptprimitives.dll under wine 8, which lacks it:
 * Rust's standard library (1.78 and later) takes its random seeds from
 * ProcessPrng there (Windows 10 and later have it). Only the smoke test of
 * tests/fmu/win64_smoke.py uses this, beside its loader; a Windows machine
 * has the real one. ProcessPrng fills the buffer from advapi32's RtlGenRandom.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x7fffffff ? 0x7fffffff : (ULONG)len;
        if (!SystemFunction036(data, n)) return FALSE;
        data += n;
        len -= n;
    }
    return TRUE;
}

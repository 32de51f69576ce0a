/* TEST-ONLY stand-in for bcryptprimitives.dll under wine 8.0, which lacks
 * it: Rust's std (1.78+) imports ProcessPrng from it for its hash-map keys.
 * Windows 10/11 ship the real one; this is never packaged into the FMU.
 * ProcessPrng over RtlGenRandom (advapi32's SystemFunction036).
 * Built by tests/win64/run.sh:
 *   x86_64-w64-mingw32-gcc -shared -o bcryptprimitives.dll \
 *       bcryptprimitives.c bcryptprimitives.def -ladvapi32 */
#include <windows.h>

BOOLEAN NTAPI SystemFunction036(PVOID buffer, ULONG length);

BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG n = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, n)) return FALSE;
        data += n;
        length -= n;
    }
    return TRUE;
}

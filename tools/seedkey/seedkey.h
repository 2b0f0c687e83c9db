/**
 * @file seedkey.h
 * @brief The firmware's XCP seed & key behind the ASAM seed & key library interface, for
 *        CANape, INCA, pyxcp and any other master that loads such a library.
 *
 * What it computes: the key UNLOCK expects for a seed (firmware/comm/xcp.h): the first 6 bytes,
 * little-endian, of SipHash-2-4(secret, "key" | seed (6 bytes) | resource), with the
 * firmware's own SipHash (firmware/comm/siphash.c, compiled in). Privileges: CAL/PAG (0x01)
 * and DAQ (0x04), the resources the slave protects; one per call, as GET_SEED asks for one.
 *
 * The secret (16 bytes) is not in the library. Each call reads it from the file the
 * environment variable RBFCTL_XCP_SECRET_FILE names: 32 hexadecimal digits, whitespace
 * ignored, the file the firmware's --xcp-secret-file and `python -m host_sim xcp
 * --secret-file` read (host_sim/xcp/key.py). Set the variable before starting the tool, for
 * example on Windows `setx RBFCTL_XCP_SECRET_FILE C:\keys\rbfctl.hex`. Nothing is cached:
 * a changed file takes effect at the next unlock, and the library wipes its copies of the
 * secret before it returns (the file is read unbuffered; what SipHash leaves of its working
 * state on the stack is not wiped). Only a regular file is read: a FIFO or a terminal is
 * refused rather than waited for.
 *
 * Build (Makefile): `make seedkey` writes
 *   build/host/librbfctl_seedkey.so   Linux (also part of `make`)
 *   build/host/rbfctl_seedkey.dll     Windows, 64 bit (for 64-bit tools)
 *   build/host/rbfctl_seedkey32.dll   Windows, 32 bit (for 32-bit tools, and for the loader
 *                                     64-bit pyxcp on Windows runs such libraries in)
 * the DLLs when MinGW-w64 is installed (tools/setup.sh installs it). `make seedkey
 * SEEDKEY_SECRET=FILE` compiles FILE's secret in instead, into build/host/seedkey_secret/
 * or SEEDKEY_DIR=DIR (same names): that library no longer needs the variable (it does not
 * read it), and whoever has a copy of it can unlock every controller that holds the secret;
 * make warns.
 *
 * Use: CANape and INCA take the library in the device's protocol settings (seed & key DLL);
 * pyxcp takes it as c.General.seed_n_key_dll, with c.General.seed_n_key_dll_same_bit_width
 * = True when it has the same word size as the Python process (docs/xcp.md, The master).
 *
 * The interface (ASAM MCD-1 XCP's seed & key DLL): C calling convention (__cdecl on Windows),
 * unsigned 32-bit result, 0 on success. Every entry point checks its pointers and lengths
 * and returns an error code rather than crash; on an error nothing is written but what the
 * function's comment says. Reentrant: no state between calls.
 */
#ifndef RBFCTL_SEEDKEY_H
#define RBFCTL_SEEDKEY_H

#include <stdint.h>

/* Exported with the C calling convention on Windows (__cdecl, undecorated names) and with
 * default visibility elsewhere; a program that uses the library includes this header without
 * RBFCTL_SEEDKEY_BUILD and gets the imports. tools/ is host code: this platform test is its. */
#if defined(_WIN32)
#if defined(RBFCTL_SEEDKEY_BUILD)
#define RBFCTL_SEEDKEY_API __declspec(dllexport)
#else
#define RBFCTL_SEEDKEY_API __declspec(dllimport)
#endif
#define RBFCTL_SEEDKEY_CALL __cdecl
#elif defined(__GNUC__)
#define RBFCTL_SEEDKEY_API __attribute__((visibility("default")))
#define RBFCTL_SEEDKEY_CALL
#else
#define RBFCTL_SEEDKEY_API
#define RBFCTL_SEEDKEY_CALL
#endif

#ifdef __cplusplus
extern "C" {
#endif

/** Result codes of the interface (TXcpSkExtFncRet). */
#define XcpSkExtFncAck 0U                      /**< done */
#define XcpSkExtFncErrPrivilegeNotAvailable 1U /**< not a privilege of this library, or no
                                                    usable secret (RBFCTL_SeedKeyProblem) */
#define XcpSkExtFncErrInvalidSeedLength 2U     /**< the seed is not 6 bytes (or NULL) */
#define XcpSkExtFncErrUnsufficientKeyLength 3U /**< the key buffer holds fewer than 6 bytes */

/** The privileges (XCP resource bits) this library computes keys for. */
#define RBFCTL_SEEDKEY_PRIVILEGES 0x05U /**< CAL/PAG 0x01 | DAQ 0x04 */

/** *privilege = the privileges a key can be computed for: 0x05 with a usable secret
 *  (XcpSkExtFncAck); 0 without one (XcpSkExtFncErrPrivilegeNotAvailable). NULL privilege:
 *  XcpSkExtFncErrPrivilegeNotAvailable. */
RBFCTL_SEEDKEY_API uint32_t RBFCTL_SEEDKEY_CALL XCP_GetAvailablePrivileges(uint8_t *privilege);

/** The key for seed[0..byteLenSeed) and one privilege (0x01 or 0x04). *byteLenKey: in, the
 *  size of key[]; out, the key's length (6). Checked in this order:
 *  privilege not 0x01 or 0x04: XcpSkExtFncErrPrivilegeNotAvailable;
 *  byteLenSeed not 6, or seed NULL: XcpSkExtFncErrInvalidSeedLength;
 *  byteLenKey or key NULL, or *byteLenKey < 6: XcpSkExtFncErrUnsufficientKeyLength;
 *  no usable secret: XcpSkExtFncErrPrivilegeNotAvailable (RBFCTL_SeedKeyProblem says why).
 *  On an error, *byteLenKey and key[] are left as they were. */
RBFCTL_SEEDKEY_API uint32_t RBFCTL_SEEDKEY_CALL
XCP_ComputeKeyFromSeed(uint8_t privilege, uint8_t byteLenSeed, const uint8_t *seed,
                       uint8_t *byteLenKey, uint8_t *key);

/** Why no key can be computed, in words (a static string), or NULL when the secret is usable:
 *  what a tool's "privilege not available" means here. Not part of the ASAM interface. */
RBFCTL_SEEDKEY_API const char *RBFCTL_SEEDKEY_CALL RBFCTL_SeedKeyProblem(void);

#ifdef __cplusplus
}
#endif

#endif /* RBFCTL_SEEDKEY_H */

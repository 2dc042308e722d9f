/* semihost.c: ARM semihosting (SYS_WRITE0, SYS_EXIT) for bare-metal Cortex-M.
 * A BKPT 0xAB with the operation in r0 and the argument in r1 traps into the debugger or,
 * here, QEMU (-semihosting-config enable=on).  Written for this demo. */
#include "fw_io.h"

#define SYS_WRITE0 0x04u
#define SYS_EXIT 0x18u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u  /* QEMU exits with status 0 */
#define ADP_STOPPED_RUNTIME_ERROR 0x20023u     /* QEMU exits with status 1 */

static unsigned long semihost(unsigned long operation, const void *argument) {
    register unsigned long r0 __asm__("r0") = operation;
    register const void *r1 __asm__("r1") = argument;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void fw_write(const char *text) {
    (void)semihost(SYS_WRITE0, text);
}

void fw_exit(int status) {
    /* 32-bit ARM: the reason code itself is the argument of SYS_EXIT */
    unsigned long reason = status == 0 ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUNTIME_ERROR;
    (void)semihost(SYS_EXIT, (const void *)reason);
    for (;;) {
    }
}

/* startup.c: vector table and reset handler for a bare-metal Cortex-M3/M4 (no OS, no libc start files).
 * Reset: copy .data from flash, zero .bss, enable the FPU when the build uses it, run main,
 * report its status through semihosting.  Symbols come from mps2.ld. */
#include <stdint.h>

#include "fw_io.h"

extern uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[], __stack_top[];
int main(void);
void fw_reset(void);
void fw_fault(void);

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)

void fw_reset(void) {
    const uint32_t *src = __data_load;
    uint32_t *dst;
    for (dst = __data_start; dst < __data_end; dst++) {
        *dst = *src++;
    }
    for (dst = __bss_start; dst < __bss_end; dst++) {
        *dst = 0u;
    }
#if defined(__ARM_FP)
    SCB_CPACR |= 0xFu << 20;  /* CP10, CP11: full access to the FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    fw_exit(main());
}

/* every exception but reset: say so and stop (the demo uses no interrupts) */
void fw_fault(void) {
    fw_write("fault: unexpected exception\n");
    fw_exit(3);
}

typedef void (*fw_handler)(void);

struct fw_vectors {
    uint32_t *initial_sp;
    fw_handler handler[15];  /* reset, NMI, HardFault, MemManage, BusFault, UsageFault, 4 reserved,
                                SVCall, DebugMonitor, reserved, PendSV, SysTick */
};

__attribute__((section(".vectors"), used)) static const struct fw_vectors fw_vector_table = {
    __stack_top,
    {fw_reset, fw_fault, fw_fault, fw_fault, fw_fault, fw_fault, 0, 0, 0, 0, fw_fault, fw_fault, 0, fw_fault,
     fw_fault},
};

/* main.c: run a fixed sequence of controller steps of one generated arm and print the torques,
 * the status of every step and the final phi-hat.  Inputs: inputs.h (make_inputs.py).
 *
 * Every number is printed twice: in decimal (9 significant digits, for reading; the last digit
 * may be off) and as the hexadecimal bit pattern of the real type (exact; what the test compares).
 * On the target (FW_TARGET) the stack below main is painted before the steps and scanned after
 * them: the deepest word written is the stack the steps used, libm and libgcc included. */
#include <stdint.h>
#include <string.h>

#include "fw_io.h"
#include "inputs.h"

void fw_probe_begin(void);
void fw_probe_end(void);

/* empty, never inlined: the instruction count of one step is taken between their addresses */
__attribute__((noinline)) void fw_probe_begin(void) {
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_probe_end(void) {
    __asm__ volatile("" ::: "memory");
}

static fw_state state;
static fw_real tau_out[FW_STEPS][FW_N];
static int status_out[FW_STEPS];
static char line[64 + 48 * (FW_N > 2 ? FW_N : 2)];

static char *put_text(char *p, const char *text) {
    while (*text != '\0') {
        *p++ = *text++;
    }
    return p;
}

static char *put_uint(char *p, unsigned long value) {
    char digits[12];
    int count = 0;
    do {
        digits[count++] = (char)('0' + value % 10u);
        value /= 10u;
    } while (value != 0u);
    while (count > 0) {
        *p++ = digits[--count];
    }
    return p;
}

/* +d.dddddddde+xx: scaled by powers of ten in double, so the last digit may be off by one */
static char *put_decimal(char *p, double value) {
    uint64_t mantissa;
    int exponent = 0, i;
    char digits[9];
    if (value != value) {
        return put_text(p, "nan");
    }
    *p++ = value < 0.0 ? '-' : '+';
    value = value < 0.0 ? -value : value;
    if (value > 1.7976931348623157e308) {
        return put_text(p, "inf");
    }
    if (value != 0.0) {
        while (value >= 10.0) {
            value /= 10.0;
            exponent++;
        }
        while (value < 1.0) {
            value *= 10.0;
            exponent--;
        }
    }
    mantissa = (uint64_t)(value * 1e8 + 0.5);
    if (mantissa >= 1000000000u) {
        mantissa /= 10u;
        exponent++;
    }
    for (i = 8; i >= 0; i--) {
        digits[i] = (char)('0' + (int)(mantissa % 10u));
        mantissa /= 10u;
    }
    *p++ = digits[0];
    *p++ = '.';
    for (i = 1; i < 9; i++) {
        *p++ = digits[i];
    }
    *p++ = 'e';
    *p++ = exponent < 0 ? '-' : '+';
    exponent = exponent < 0 ? -exponent : exponent;
    if (exponent < 10) {
        *p++ = '0';
    }
    return put_uint(p, (unsigned long)exponent);
}

static char *put_bits(char *p, fw_real value) {
    static const char hex[] = "0123456789abcdef";
    uint64_t bits;
    int i, digits;
    if (sizeof value == sizeof(uint32_t)) {
        uint32_t word;
        memcpy(&word, &value, sizeof word);
        bits = word;
        digits = 8;
    } else {
        memcpy(&bits, &value, sizeof bits);
        digits = 16;
    }
    for (i = digits - 1; i >= 0; i--) {
        *p++ = hex[(bits >> (4 * i)) & 0xFu];
    }
    return p;
}

/* "<label> <index> [status <s>] <decimal>... hex <bits>..." */
static void print_values(const char *label, int index, int status, const fw_real *values, int count) {
    char *p = put_text(line, label);
    int i;
    *p++ = ' ';
    p = put_uint(p, (unsigned long)index);
    if (status >= 0) {
        p = put_uint(put_text(p, " status "), (unsigned long)status);
    }
    for (i = 0; i < count; i++) {
        *p++ = ' ';
        p = put_decimal(p, (double)values[i]);
    }
    p = put_text(p, " hex");
    for (i = 0; i < count; i++) {
        *p++ = ' ';
        p = put_bits(p, values[i]);
    }
    *p++ = '\n';
    *p = '\0';
    fw_write(line);
}

#ifdef FW_TARGET
extern uint32_t __stack_limit[];
#define FW_PAINT 0xC0FFEE55u

static uintptr_t stack_pointer(void) {
    uintptr_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

/* fill the free stack below this function's frame with FW_PAINT */
__attribute__((noinline)) static void paint_stack(void) {
    uint32_t *word;
    uintptr_t below = stack_pointer() - 16u;
    for (word = __stack_limit; (uintptr_t)word < below; word++) {
        *word = FW_PAINT;
    }
}

static uintptr_t deepest_written(void) {
    const uint32_t *word = __stack_limit;
    while (*word == FW_PAINT) {
        word++;
    }
    return (uintptr_t)word;
}
#endif

int main(void) {
    int k, j;
#ifdef FW_TARGET
    uintptr_t top = stack_pointer(), deepest;
    paint_stack();
#endif
    fw_init(&state);
    for (j = 0; j < FW_P; j++) {
        state.Gamma[j] *= FW_GAMMA_SCALE;
    }
    for (k = 0; k < FW_STEPS; k++) {
        if (k == FW_PROBE_STEP) {
            fw_probe_begin();
        }
        status_out[k] = fw_step(&state, fw_q[k], fw_qd[k], fw_xd[k], fw_xd_dot[k], fw_xd_ddot[k], tau_out[k]);
        if (k == FW_PROBE_STEP) {
            fw_probe_end();
        }
    }
#ifdef FW_TARGET
    deepest = deepest_written();
#endif
    fw_write("symgen firmware demo: " FW_ARM " (" FW_VARIANT "), ");
    *put_text(put_uint(line, FW_STEPS), " steps\n") = '\0';
    fw_write(line);
    for (k = 0; k < FW_STEPS; k++) {
        print_values("tau", k, status_out[k], tau_out[k], FW_N);
    }
    for (j = 0; j < FW_P; j++) {
        print_values("phi", j, -1, &state.phi[j], 1);
    }
#ifdef FW_TARGET
    *put_text(put_uint(put_text(line, "stack "), (unsigned long)(top - deepest)), " bytes used by the steps\n") = '\0';
    fw_write(line);
    if (deepest == (uintptr_t)__stack_limit) {
        fw_write("error: stack exhausted\n");
        return 1;
    }
#endif
    fw_write("done\n");
    return 0;
}
